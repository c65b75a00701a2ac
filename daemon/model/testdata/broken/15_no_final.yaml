version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions: [{on: go, target: b}]
  - id: b
    transitions: [{on: go, target: a}]
