# tests/frames/frames.yaml — the model of the frames scenario (tests/frames_e2e_test.cc):
# watch 10 frames of the toy camera world's camera `head` (every pixel checked), then hold
# one frame for 300 ms of wall clock while waiting on the world (virtual time must not pass
# it), then finish.
version: 1
model: frames
inputs:
  tick: {kind: observation}
actions:
  perception.watch_frames:
    class: recognition
    deadline: 2s
    result:
      pixels: {type: int, min: 0, max: 2000000000}
  perception.hold_frame:
    class: recognition
    deadline: 2s
    result:
      taken_at: {type: int, min: 0, max: 2000000000}
      released_at: {type: int, min: 0, max: 2000000000}
initial: watching
states:
  - id: watching
    entry:
      - invoke: perception.watch_frames
        as: watched
        args: {camera: head, frames: 10}
        deadline: 2s
        on_failure: {target: watch_failed}
        on_timeout: {target: watch_timed_out}
    transitions:
      - {on: watched, target: holding}
  - id: holding
    entry:
      - invoke: perception.hold_frame
        as: held
        args: {camera: head, hold_ms: 300}
        deadline: 2s
        on_failure: {target: hold_failed}
        on_timeout: {target: hold_timed_out}
    transitions:
      - {on: held, target: done}
  - {id: done, final: true}
  - {id: watch_failed, final: true}
  - {id: watch_timed_out, final: true}
  - {id: hold_failed, final: true}
  - {id: hold_timed_out, final: true}
