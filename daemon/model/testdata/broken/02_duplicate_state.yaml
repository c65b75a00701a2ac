version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions: [{on: go, target: done}]
  - id: a
  - id: done
    final: true
