version: 1
model: broken
inputs:
  go: {kind: human_signal}
descriptors:
  n: {type: int, min: 0, max: 4, initial: 7}
states:
  - id: a
    transitions: [{on: go, target: done}]
  - id: done
    final: true
