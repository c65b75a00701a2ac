version: 1
model: broken
inputs:
  go: {kind: human_signal}
domains:
  position: [A1, A2, B1, B2]
descriptors:
  attached: {type: set, of: position}
  holds: {type: bool}
states:
  - id: a
    transitions:
      - on: go
        target: done
        do:
          - set: {attached: holds}
  - id: done
    final: true
