version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions: [{on: stop, target: done}]
  - id: done
    final: true
