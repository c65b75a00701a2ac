version: 1
model: broken
inputs:
  go: {kind: human_signal}
descriptors:
  holds: {type: bool}
states:
  - id: a
    transitions:
      - {on: go, guard: holds, target: done}
      - {on: go, else: true, target: a}
      - {on: go, else: true, target: done}
  - id: done
    final: true
