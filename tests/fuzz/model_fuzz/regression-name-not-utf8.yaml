version: 1
model: tinyÿÿÿÿ
states:
  - id: a
    transitions: [{on: go, target: done}]
  - id: done
    final: true
inputs:
  go: {kind: human_signal}
