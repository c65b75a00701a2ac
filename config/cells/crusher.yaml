# The crusher-unit cell of paper 001 (28 tasks, worker + Franka Panda) with the crusher
# world (sim/crusher, plugin sim.crusher) standing in for the robot and the worker: it
# answers the Panda's motion.* requests after seeded durations, signals the worker's
# task_done after the worker's seeded duration and gives the start_signal at time 0.
# The allocation plugin answers allocation.allocate; speech.say goes to the console.
# Fields: daemon/core/config.h (CellConfig). Paths are relative to this file.
name: crusher
model: ../models/crusher_unit.yaml
world: sim.crusher
actions:
  allocation.: hrc.allocation.hfsm
  motion.: sim.crusher
  speech.say: hrc.speech.console
# The cell description (docs/cell.md): read once by hrcd, recorded in the run start and
# served to the plugins through hrc.cell/1, so neither a plugin nor replay reads these files.
description:
  agents: [../agents/human.yaml, ../agents/panda.yaml]
  objects: ../objects/crusher.yaml
  tasks: crusher/tasks.yaml
plugins:
  hrc.allocation.hfsm:
    config_dir: ..          # only under a host without hrc.cell/1 (docs/allocation.md)
    cell: crusher
    policy: greedy          # greedy | sequential | planned
    e_limit: 0.4
    seed: 1
  sim.crusher:
    config_dir: ..
    cell: crusher
    seed: 1
    spread: 0.15            # each duration × a seeded factor in [0.85, 1.15]
seeds:
  world: 1
