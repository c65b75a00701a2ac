version: 1
model: broken
inputs:
  go: {kind: human_signal}
descriptors:
  n: {type: int, min: 0, max: 4}
states:
  - id: a
    transitions:
      - {on: go, guard: "n < 3", target: done}
      - {on: go, guard: "n > 1", target: a}
  - id: done
    final: true
