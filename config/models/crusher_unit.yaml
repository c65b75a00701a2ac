# config/models/crusher_unit.yaml — paper 001's HFSM task-allocation framework for the
# crusher unit of a smoothie machine (Fig. 1: start_signal -> task selector -> new_task ->
# task allocator -> instructions (human) / task executor (robot) -> task_finished -> task
# selector ... no_more_task -> done), in the format of docs/task-models.md.
#
# The top level runs one region per agent, so the worker and the Panda each have a task
# in flight at once (the shaft and motor branches of Fig. 7 run in parallel). The task
# list, precedence and elementary tasks are NOT repeated here: they come from the cell's
# one task file (tasks_file:) and the for_each templates below are instantiated per task.
version: 1
model: crusher_unit
doc: "Crusher-unit assembly, HFSM allocation (paper 001): 28 tasks, worker + Franka Panda."
tasks_file: ../cells/crusher/tasks.yaml

domains:
  task: $tasks                       # T1 ... T28 from the tasks file
  task_status: [pending, human, robot, done]
  agent_or_none: [none, human, robot]
  decision: [start, wait, none]

# Per task: its status (group status), who took it (by), the virtual time in ms it was
# assigned (started) and done (ended), and the worker's measured workload on it: the sum of
# the Eq. 4 energies (in micro-units, energy x 1e6) of the human.posture samples taken
# while the worker was on it (esum) and how many (esamples); all sent with every
# allocation request.
descriptors:
  - for_each: task
    in: tasks
    items:
      - {id: "status_${task.id}", type: enum, of: task_status, initial: pending, group: status,
         doc: "${task.name}"}
      - {id: "by_${task.id}", type: enum, of: agent_or_none, initial: none, group: by,
         doc: "who took ${task.id}"}
      - {id: "started_${task.id}", type: int, min: 0, max: 2000000000, group: started,
         doc: "virtual time (ms) ${task.id} was assigned; 0 until then"}
      - {id: "ended_${task.id}", type: int, min: 0, max: 2000000000, group: ended,
         doc: "virtual time (ms) ${task.id} was done; 0 until then"}
      - {id: "esum_${task.id}", type: int, min: 0, max: 2000000000, group: esum,
         doc: "sum of allocation.energy energy_uj over the worker's samples on ${task.id}"}
      - {id: "esamples_${task.id}", type: int, min: 0, max: 1000000, group: esamples,
         doc: "how many joint-angle samples of the worker on ${task.id} are in esum"}

inputs:
  start_signal: {kind: operator, doc: "launches the assembly (Fig. 1 start_signal)"}
  task_done: {kind: human_signal, doc: "the worker's button: the human's task is achieved"}
  human.posture:
    kind: observation
    doc: "the worker's upper-body joint angles (degrees) while on task (the simulated
      worker, or a motion-capture suit): Eq. 4's inputs"
    fields:
      task: {type: enum, of: task}
      trunk: {type: int, min: -360, max: 360}
      neck: {type: int, min: -360, max: 360}
      shoulder_left: {type: int, min: -360, max: 360}
      shoulder_right: {type: int, min: -360, max: 360}
      elbow_left: {type: int, min: -360, max: 360}
      elbow_right: {type: int, min: -360, max: 360}
      wrist_left: {type: int, min: -360, max: 360}
      wrist_right: {type: int, min: -360, max: 360}

actions:
  allocation.allocate:
    class: allocation
    deadline: 10s
    doc: "task allocator (Fig. 3): answers the asking agent with start TASK, wait or none"
    # The fields the guards read; any other field of the result (the plugin's agent,
    # policy, request, answer) is ignored. task comes only with decision start.
    result:
      decision: {type: enum, of: decision}
      task: {type: enum, of: task, optional: true}
  allocation.energy:
    class: allocation
    deadline: 10s
    doc: "Eq. 4 of one joint-angle sample under the cell's calibration (energy_uj = E x 1e6)"
    result:
      energy_uj: {type: int, min: 0, max: 2000000000}
  motion.move_to_object: {class: manipulation, deadline: 60s}
  motion.grasp: {class: manipulation, deadline: 30s}
  motion.move_to_target: {class: manipulation, deadline: 60s}
  motion.release: {class: manipulation, deadline: 30s}
  motion.screw: {class: manipulation, deadline: 120s}
  motion.connect: {class: manipulation, deadline: 60s}

initial: idle
states:
  - id: idle
    doc: "Before the start_signal."
    transitions:
      - on: start_signal
        target: assembly

  - id: assembly
    parallel: true
    doc: "Task selector + allocator + instructor/executor, one region per agent."
    transitions:
      - on: done
        target: done
        do:
          - say: "The crusher unit is assembled."
    regions:
      # ------------------------------------------------------------------ the worker
      - id: human
        initial: selecting
        states:
          - id: selecting
            doc: "Task selector + allocator for the worker: ask which ready task is theirs."
            entry:
              - invoke: allocation.allocate
                args: {agent: human, now: $now, status: "$group:status", by: "$group:by",
                       started: "$group:started", ended: "$group:ended",
                       energy: "$group:esum", samples: "$group:esamples"}
                on_failure: {target: waiting}
                on_timeout: {target: waiting}
            transitions:
              - on: task_finished
                target: selecting
              - for_each: task
                in: tasks
                items:
                  - on: allocation.allocate
                    guard: "result.decision == start && result.task == ${task.id} && status_${task.id} == pending && ${task.after_all:status_% == done}"
                    target: "instructing_${task.id}"
                    do:
                      - set: {"status_${task.id}": human, "by_${task.id}": human,
                              "started_${task.id}": now}
                      - say: "${task.instruction}"
              - on: allocation.allocate
                guard: "result.decision == wait"
                target: waiting
              - on: allocation.allocate
                guard: "result.decision == none"
                target: finished
              - on: allocation.allocate
                else: true
                target: waiting
          - id: waiting
            doc: "Nothing for the worker now: wait for a task to finish (or poll)."
            transitions:
              - on: task_finished
                target: selecting
              - after: 5s
                target: selecting
          - for_each: task
            in: tasks
            items:
              - id: "instructing_${task.id}"
                kind: dynamic
                doc: "Communication instructor: the worker does ${task.id} (${task.name})."
                transitions:
                  - on: task_done
                    target: selecting
                    do:
                      - set: {"status_${task.id}": done, "ended_${task.id}": now}
                      - raise: task_finished
                  # The worker's joint angles on this task: score each sample (Eq. 4) and
                  # add it to the task's measured workload. Targetless, so the state is not
                  # exited: a sample's request still pending when the next sample comes is
                  # not cancelled (a self-transition would cancel it). task_done exits the
                  # state and cancels a request still pending then: that sample is dropped.
                  - on: human.posture
                    guard: "result.task == ${task.id}"
                    do:
                      - invoke: allocation.energy
                        args: {trunk: $result.trunk, neck: $result.neck,
                               shoulder_left: $result.shoulder_left,
                               shoulder_right: $result.shoulder_right,
                               elbow_left: $result.elbow_left, elbow_right: $result.elbow_right,
                               wrist_left: $result.wrist_left, wrist_right: $result.wrist_right}
                        on_failure: {doc: "a sample that cannot be scored is not counted"}
                        on_timeout: {doc: "a sample that cannot be scored is not counted"}
                  - on: allocation.energy
                    do:
                      - set: {"esum_${task.id}": "esum_${task.id} + result.energy_uj",
                              "esamples_${task.id}": "esamples_${task.id} + 1"}
          - id: finished
            final: true

      # ------------------------------------------------------------------ the robot
      - id: robot
        initial: selecting
        states:
          - id: selecting
            doc: "Task selector + allocator for the robot."
            entry:
              - invoke: allocation.allocate
                args: {agent: robot, now: $now, status: "$group:status", by: "$group:by",
                       started: "$group:started", ended: "$group:ended",
                       energy: "$group:esum", samples: "$group:esamples"}
                on_failure: {target: waiting}
                on_timeout: {target: waiting}
            transitions:
              - on: task_finished
                target: selecting
              - for_each: task
                in: tasks
                items:
                  - on: allocation.allocate
                    guard: "result.decision == start && result.task == ${task.id} && !${task.human_only} && status_${task.id} == pending && ${task.after_all:status_% == done}"
                    target: "exec_${task.id}"
                    do:
                      - set: {"status_${task.id}": robot, "by_${task.id}": robot,
                              "started_${task.id}": now}
                      - say: "I will do ${task.id}: ${task.name}."
              - on: allocation.allocate
                guard: "result.decision == wait"
                target: waiting
              - on: allocation.allocate
                guard: "result.decision == none"
                target: finished
              - on: allocation.allocate
                else: true
                target: waiting
          - id: waiting
            transitions:
              - on: task_finished
                target: selecting
              - after: 5s
                target: selecting
          - for_each: task
            in: tasks
            items:
              - id: "exec_${task.id}"
                doc: "Task executor: ${task.id} (${task.name}) as its elementary tasks."
                transitions:
                  - on: done
                    target: selecting
                    do:
                      - set: {"status_${task.id}": done, "ended_${task.id}": now}
                      - raise: task_finished
                states:
                  - for_each: step
                    in: task.steps
                    items:
                      - id: "${step.state}"
                        kind: dynamic
                        doc: "${step.subtask}: ${step.kind} ${step.object}"
                        entry:
                          - invoke: "motion.${step.kind}"
                            args: {task: "${task.id}", object: "${step.object}", target: "${step.target}"}
                            on_failure: {target: "${step.state}", say: "I could not ${step.kind} the ${step.object}; I will try again."}
                            on_timeout: {target: "${step.state}"}
                        transitions:
                          - on: "motion.${step.kind}"
                            target: "${step.next}"
                  - id: finished
                    final: true
          - id: finished
            final: true

  - id: done
    final: true
