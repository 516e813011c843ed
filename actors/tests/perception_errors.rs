//! Frames perception cannot use are refused with typed errors, and leave the state alone.

use actors::perception::{Perception, PerceptionError, PerceptionParams};

#[test]
fn wrong_size_length_and_encoding_are_typed_errors() {
    let mut p = Perception::new(PerceptionParams::default()).unwrap();
    let good = vec![90u8; 640 * 480 * 3];
    assert!(matches!(
        p.push(&good[..320 * 240 * 3], 320, 240, "rgb8"),
        Err(PerceptionError::WrongSize {
            width: 320,
            height: 240,
            expected_width: 640,
            expected_height: 480
        })
    ));
    assert!(matches!(
        p.push(&good[..good.len() - 1], 640, 480, "rgb8"),
        Err(PerceptionError::WrongLength {
            expected: 921_600,
            ..
        })
    ));
    assert!(matches!(
        p.push(&good, 640, 480, "mono8"),
        Err(PerceptionError::UnsupportedEncoding(e)) if e == "mono8"
    ));
    // Nothing was taken: the first good frame still starts the sequence.
    assert!(p.push(&good, 640, 480, "bgr8").unwrap().is_none());
    assert!(p.push(&good, 640, 480, "rgb8").unwrap().is_some());
    p.reset();
    assert!(p.push(&good, 640, 480, "rgb8").unwrap().is_none());
}

#[test]
fn invalid_parameters_are_refused() {
    let mut params = PerceptionParams::default();
    params.dis.grad_descent_iters = 0;
    assert!(matches!(
        Perception::new(params),
        Err(PerceptionError::InvalidParameter { .. })
    ));
    let params = PerceptionParams {
        moving_threshold: f32::NAN,
        ..Default::default()
    };
    assert!(Perception::new(params).is_err());
}
