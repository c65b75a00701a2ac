version: 1
model: broken
inputs:
  go: {kind: human_signal}
descriptors:
  holds: {type: bool}
  n: {type: int, min: 0, max: 4}
states:
  - id: a
    transitions:
      - {on: go, guard: "holds == n", target: done}
  - id: done
    final: true
