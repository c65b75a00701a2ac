version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    entry:
      - invoke: gripper.squeeze
        deadline: 1s
        on_failure: {target: done}
        on_timeout: {target: done}
    transitions: [{on: go, target: done}]
  - id: done
    final: true
