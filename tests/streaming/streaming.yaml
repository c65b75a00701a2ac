# tests/streaming/streaming.yaml — the model of the streaming scenario
# (tests/streaming_e2e_test.cc): two streaming perception requests at once, in two regions.
# `watch` must see 10 ticks of the 30 Hz toy world (333.3 ms) and has 1 s; `short` must see
# 10 ticks too but has 200 ms, so its deadline fires in virtual time while it waits.
version: 1
model: streaming
inputs:
  frame: {kind: observation}
actions:
  perception.watch_ticks:
    class: recognition
    deadline: 1s
    result:
      ticks: {type: int, min: 0, max: 1000}
      at: {type: int, min: 0, max: 2000000000}
initial: watching
states:
  - id: watching
    regions:
      - id: long_region
        initial: watch
        states:
          - id: watch
            entry:
              - invoke: perception.watch_ticks
                as: watched
                args: {ticks: 10}
                deadline: 1s
                on_failure: {target: watch_failed}
                on_timeout: {target: watch_timed_out}
            transitions:
              - {on: watched, target: watch_done}
          - {id: watch_done, final: true}
          - {id: watch_failed, final: true}
          - {id: watch_timed_out, final: true}
      - id: short_region
        initial: short
        states:
          - id: short
            entry:
              - invoke: perception.watch_ticks
                as: short_watched
                args: {ticks: 10}
                deadline: 200ms
                on_failure: {target: short_failed}
                on_timeout: {target: short_timed_out}
            transitions:
              - {on: short_watched, target: short_done}
          - {id: short_done, final: true}
          - {id: short_failed, final: true}
          - {id: short_timed_out, final: true}
    transitions:
      - {on: done.state.watching, target: finished}
  - {id: finished, final: true}
