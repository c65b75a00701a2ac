// sim/script/actions.inc — the actions the script world offers (descriptor list).
// The ABI lists actions statically, so this names every perception.* and motion.*
// action of config/models/table_assembly.yaml; the cell routes them here.
inline constexpr const char* kScriptActions[] = {
    "perception.track_hands",
    nullptr,
};
