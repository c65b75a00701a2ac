version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    entry:
      - invoke: perception.verify_leg
        deadline: 5s
        on_failure: {target: a}
        on_timeout: {target: a}
    transitions:
      - {on: perception.verify_leg, guard: result.attached, target: done}
  - id: done
    final: true
