# plugins/speech/ — hrc_speech.so ("hrc.speech/1"): prints verbal messages with their
# virtual time. Built like any out-of-tree plugin, with hrc_add_plugin().
find_package(nlohmann_json 3.10 REQUIRED)
hrc_add_plugin(hrc_speech SOURCES speech_plugin.cc LIBS nlohmann_json::nlohmann_json)
hrc_defaults(hrc_speech)
