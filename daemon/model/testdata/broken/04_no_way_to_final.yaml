version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions: [{on: go, target: trap}]
  - id: trap
    transitions: [{on: go, target: trap}]
  - id: done
    final: true
