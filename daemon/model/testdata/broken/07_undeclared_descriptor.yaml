version: 1
model: broken
inputs:
  go: {kind: human_signal}
states:
  - id: a
    transitions:
      - {on: go, guard: "legs_attached == 2", target: done}
  - id: done
    final: true
