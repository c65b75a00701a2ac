version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitons: [{on: go, target: done}]
  - id: done
    final: true
