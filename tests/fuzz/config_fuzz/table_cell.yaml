# The table cell of paper 000 with the script world (sim/script) standing in for
# perception and the robot: it answers perception.* and motion.* requests from a
# script of expectations; speech.say goes to the console speech plugin.
# Fields: daemon/core/config.h (CellConfig). Paths are relative to this file.
name: table
model: ../models/table_assembly.yaml
world: sim.script
actions:
  perception.: sim.script
  motion.: sim.script
  speech.say: hrc.speech.console
plugins:
  sim.script:
    script: ../scripts/table_seq1.yaml
seeds:
  world: 1
