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

# Per task: its status (group status), who took it (by), and the virtual time in ms it
# was assigned (started) and done (ended), all sent with every allocation request.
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

inputs:
  start_signal: {kind: operator, doc: "launches the assembly (Fig. 1 start_signal)"}
  task_done: {kind: human_signal, doc: "the worker's button: the human's task is achieved"}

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
                       started: "$group:started", ended: "$group:ended"}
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
                       started: "$group:started", ended: "$group:ended"}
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
