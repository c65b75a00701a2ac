version: 1
model: broken
inputs:
  go: {kind: human_signal}
initial: start_here
states:
  - id: a
    transitions: [{on: go, target: done}]
  - id: done
    final: true
