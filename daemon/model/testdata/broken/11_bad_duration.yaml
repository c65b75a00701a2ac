version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions:
      - {after: 10 parsecs, target: done}
  - id: done
    final: true
