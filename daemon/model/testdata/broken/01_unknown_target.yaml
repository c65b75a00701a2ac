version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions:
      - on: go
        target: nowhere
  - id: done
    final: true
