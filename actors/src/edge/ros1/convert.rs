//! ROS 1 messages to and from selfother's, pure: stamps, joint states, images (raw and JPEG)
//! and the arm's trajectories. Nothing here panics on what a ROS peer sends: every problem is
//! a [`FrameError`] the caller counts.

use lcmtypes::selfother::{Header, Image, JointState};
use roslibrust::codegen::integral_types::{Duration as RosDuration, Time};
use tiago::ARM;

use super::msgs::{sensor_msgs, std_msgs, trajectory_msgs};

/// What is wrong with a ROS message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FrameError {
    #[error("/joint_states lacks {0}")]
    MissingJoint(&'static str),
    #[error("/joint_states has no {what} for {joint} ({len} values for {names} names)")]
    ShortArray {
        joint: &'static str,
        what: &'static str,
        len: usize,
        names: usize,
    },
    #[error("/joint_states {joint} is not finite (position {position}, velocity {velocity})")]
    NonFinite {
        joint: &'static str,
        position: f64,
        velocity: f64,
    },
    #[error("image encoding '{0}' (the bridge reads rgb8 and bgr8)")]
    Encoding(String),
    #[error("image is {width}x{height}; the pipeline expects {expected_width}x{expected_height}")]
    Size {
        width: u32,
        height: u32,
        expected_width: u32,
        expected_height: u32,
    },
    #[error("image step {step} is less than {width} pixels of 3 bytes")]
    Step { step: u32, width: u32 },
    #[error("image has {got} bytes of data, {need} needed")]
    Data { got: usize, need: usize },
    #[error("compressed image format '{0}' (the bridge reads JPEG)")]
    Format(String),
    #[error("JPEG does not decode: {0}")]
    Jpeg(String),
}

/// A ROS stamp as `header.utime` (µs since the epoch).
pub fn utime(t: &Time) -> i64 {
    i64::from(t.secs) * 1_000_000 + i64::from(t.nsecs) / 1_000
}

/// `header.utime` as a ROS stamp.
pub fn stamp(utime: i64) -> Time {
    Time {
        secs: utime.div_euclid(1_000_000) as i32,
        nsecs: (utime.rem_euclid(1_000_000) * 1_000) as i32,
    }
}

/// µs as a ROS duration.
pub fn duration(us: i64) -> RosDuration {
    RosDuration {
        sec: us.div_euclid(1_000_000) as i32,
        nsec: (us.rem_euclid(1_000_000) * 1_000) as i32,
    }
}

/// A ROS duration in µs.
pub fn duration_us(d: &RosDuration) -> i64 {
    i64::from(d.sec) * 1_000_000 + i64::from(d.nsec) / 1_000
}

/// The stamp a message gets: its ROS header stamp, or — for a publisher that leaves it at
/// zero — `received`, the bridge's clock when it came (then `true`).
pub fn stamp_or(h: &std_msgs::Header, received: i64) -> (i64, bool) {
    match utime(&h.stamp) {
        0 => (received, true),
        t => (t, false),
    }
}

fn header(source: &str, utime: i64, seq: i64) -> Header {
    Header {
        utime,
        seq,
        source: source.to_owned(),
    }
}

/// `/joint_states` (every joint of the robot, any order) stamped `utime`, as a `JOINT_STATE`
/// of the seven arm joints, picked by name. Empty velocity and effort arrays are allowed (ROS
/// makes every array optional): velocities then come from the positions' change since
/// `previous` (the last `JOINT_STATE` made), 0 without one. Missing positions, arrays shorter
/// than the names, or non-finite values are errors.
pub fn joint_state(
    source: &str,
    js: &sensor_msgs::JointState,
    utime: i64,
    seq: i64,
    previous: Option<&JointState>,
) -> Result<JointState, FrameError> {
    let mut position = Vec::with_capacity(7);
    let mut velocity = Vec::with_capacity(7);
    let dt = previous
        .map(|p| (utime - p.header.utime) as f64 * 1e-6)
        .filter(|dt| *dt > 0.0);
    for (i, joint) in ARM.iter().enumerate() {
        let k = js
            .name
            .iter()
            .position(|n| n == joint.name)
            .ok_or(FrameError::MissingJoint(joint.name))?;
        let get = |values: &[f64], what| {
            values.get(k).copied().ok_or(FrameError::ShortArray {
                joint: joint.name,
                what,
                len: values.len(),
                names: js.name.len(),
            })
        };
        let p = get(&js.position, "position")?;
        let v = match (js.velocity.is_empty(), previous.zip(dt)) {
            (false, _) => get(&js.velocity, "velocity")?,
            (true, Some((prev, dt))) => (p - prev.position[i]) / dt,
            (true, None) => 0.0,
        };
        if !(p.is_finite() && v.is_finite()) {
            return Err(FrameError::NonFinite {
                joint: joint.name,
                position: p,
                velocity: v,
            });
        }
        position.push(p);
        velocity.push(v);
    }
    Ok(JointState {
        header: header(source, utime, seq),
        num_joints: 7,
        name: ARM.iter().map(|j| j.name.to_owned()).collect(),
        position,
        velocity,
        effort: vec![0.0; 7],
    })
}

/// The image size the pipeline is configured for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ImageSize {
    pub width: u32,
    pub height: u32,
}

impl ImageSize {
    /// TIAGo's head camera.
    pub const TIAGO: Self = Self {
        width: tiago::ros::CAMERA_WIDTH,
        height: tiago::ros::CAMERA_HEIGHT,
    };

    fn check(self, width: u32, height: u32) -> Result<(), FrameError> {
        if (width, height) != (self.width, self.height) {
            return Err(FrameError::Size {
                width,
                height,
                expected_width: self.width,
                expected_height: self.height,
            });
        }
        Ok(())
    }
}

/// `sensor_msgs/Image` (`rgb8` or `bgr8`, rows padded or not) as a `CAMERA_RGB` with packed
/// rows.
pub fn image(
    source: &str,
    img: &sensor_msgs::Image,
    utime: i64,
    seq: i64,
    size: ImageSize,
) -> Result<Image, FrameError> {
    if !matches!(img.encoding.as_str(), "rgb8" | "bgr8") {
        return Err(FrameError::Encoding(img.encoding.clone()));
    }
    size.check(img.width, img.height)?;
    let row = img.width as usize * 3;
    if (img.step as usize) < row {
        return Err(FrameError::Step {
            step: img.step,
            width: img.width,
        });
    }
    let step = img.step as usize;
    let need = step * (img.height as usize - 1) + row;
    if img.data.len() < need {
        return Err(FrameError::Data {
            got: img.data.len(),
            need,
        });
    }
    let data = if step == row {
        img.data[..row * img.height as usize].to_vec()
    } else {
        img.data
            .chunks(step)
            .take(img.height as usize)
            .flat_map(|r| &r[..row])
            .copied()
            .collect()
    };
    Ok(packed(
        header(source, utime, seq),
        img.width,
        img.height,
        &img.encoding,
        data,
    ))
}

fn packed(header: Header, width: u32, height: u32, encoding: &str, data: Vec<u8>) -> Image {
    Image {
        header,
        width: width as i32,
        height: height as i32,
        row_stride: width as i32 * 3,
        encoding: encoding.to_owned(),
        size: data.len() as i32,
        data,
    }
}

/// `sensor_msgs/CompressedImage` (JPEG, as image_transport's `compressed` plugin sends) as an
/// `rgb8` `CAMERA_RGB`.
pub fn compressed(
    source: &str,
    img: &sensor_msgs::CompressedImage,
    utime: i64,
    seq: i64,
    size: ImageSize,
) -> Result<Image, FrameError> {
    let format = img.format.to_ascii_lowercase();
    if !(format.contains("jpeg") || format.contains("jpg")) {
        return Err(FrameError::Format(img.format.clone()));
    }
    use zune_jpeg::zune_core::{colorspace::ColorSpace, options::DecoderOptions};
    let options = DecoderOptions::default()
        .jpeg_set_out_colorspace(ColorSpace::RGB)
        .set_max_width(size.width as usize)
        .set_max_height(size.height as usize);
    let mut decoder = zune_jpeg::JpegDecoder::new_with_options(img.data.as_slice(), options);
    decoder
        .decode_headers()
        .map_err(|e| FrameError::Jpeg(format!("{e:?}")))?;
    let (w, h) = decoder
        .dimensions()
        .ok_or_else(|| FrameError::Jpeg("no dimensions".into()))?;
    size.check(w as u32, h as u32)?;
    let mut data = vec![0; w * h * 3];
    decoder
        .decode_into(&mut data)
        .map_err(|e| FrameError::Jpeg(format!("{e:?}")))?;
    Ok(packed(
        header(source, utime, seq),
        w as u32,
        h as u32,
        "rgb8",
        data,
    ))
}

/// A one-point trajectory for the seven arm joints: reach `target` in `time_from_start_us`.
pub fn arm_trajectory(
    target: [f64; 7],
    time_from_start_us: i64,
) -> trajectory_msgs::JointTrajectory {
    trajectory_msgs::JointTrajectory {
        // A zero stamp: "start now", as the controller reads it.
        header: std_msgs::Header::default(),
        joint_names: ARM.iter().map(|j| j.name.to_owned()).collect(),
        points: vec![trajectory_msgs::JointTrajectoryPoint {
            positions: target.to_vec(),
            time_from_start: duration(time_from_start_us),
            ..Default::default()
        }],
    }
}

/// Why the fake TIAGo's controller refuses a trajectory message.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum JointNamesError {
    #[error("the trajectory names joint '{0}', which is not an arm joint")]
    Unknown(String),
    #[error("the trajectory does not name {0} (every arm joint is needed)")]
    Missing(&'static str),
}

/// A trajectory message's points as (time from start µs, positions in arm_1 … arm_7 order);
/// its joints may come in any order but must be the seven arm joints.
pub fn arm_points(
    msg: &trajectory_msgs::JointTrajectory,
) -> Result<Vec<(i64, Vec<f64>)>, JointNamesError> {
    if let Some(n) = msg
        .joint_names
        .iter()
        .find(|n| ARM.iter().all(|j| j.name != n.as_str()))
    {
        return Err(JointNamesError::Unknown(n.clone()));
    }
    let index: Vec<usize> = ARM
        .iter()
        .map(|j| {
            msg.joint_names
                .iter()
                .position(|n| n == j.name)
                .ok_or(JointNamesError::Missing(j.name))
        })
        .collect::<Result<_, _>>()?;
    Ok(msg
        .points
        .iter()
        .map(|p| {
            let positions = if p.positions.len() == msg.joint_names.len() {
                index.iter().map(|&k| p.positions[k]).collect()
            } else {
                // Left for Trajectory::new to refuse with the length it has.
                p.positions.clone()
            };
            (duration_us(&p.time_from_start), positions)
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot_joint_state() -> sensor_msgs::JointState {
        // Every joint of the robot, in Gazebo's order; arm_k at position k/10.
        let names = tiago::ros::JOINT_NAMES;
        let pos: Vec<f64> = names
            .iter()
            .map(|n| {
                match n
                    .strip_prefix("arm_")
                    .and_then(|r| r[..1].parse::<f64>().ok())
                {
                    Some(k) => k / 10.0,
                    None => 9.0,
                }
            })
            .collect();
        sensor_msgs::JointState {
            header: std_msgs::Header {
                seq: 4,
                stamp: Time {
                    secs: 12,
                    nsecs: 345_678_901,
                },
                frame_id: String::new(),
            },
            name: names.iter().map(|s| s.to_string()).collect(),
            velocity: pos.iter().map(|p| -p).collect(),
            position: pos,
            effort: Vec::new(),
        }
    }

    #[test]
    fn stamps_round_trip() {
        let t = Time {
            secs: 1_700_000_000,
            nsecs: 123_456_000,
        };
        assert_eq!(utime(&t), 1_700_000_000_123_456);
        assert_eq!(stamp(utime(&t)), t);
        assert_eq!(duration_us(&duration(2_500_000)), 2_500_000);
    }

    #[test]
    fn the_arm_joints_are_picked_by_name_in_any_order() {
        let mut js = robot_joint_state();
        js.name.reverse();
        js.position.reverse();
        js.velocity.reverse();
        let (utime, unstamped) = stamp_or(&js.header, 99);
        assert_eq!((utime, unstamped), (12_345_678, false));
        let out = joint_state("b", &js, utime, 7, None).unwrap();
        assert_eq!(out.header.utime, 12_345_678);
        assert_eq!(out.header.seq, 7);
        assert_eq!(out.name[0], "arm_1_joint");
        assert_eq!(out.position, [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7]);
        assert_eq!(out.velocity[6], -0.7);
    }

    #[test]
    fn bad_joint_states_are_errors() {
        let mut js = robot_joint_state();
        js.name.retain(|n| n != "arm_4_joint");
        assert_eq!(
            joint_state("b", &js, 1, 0, None),
            Err(FrameError::MissingJoint("arm_4_joint"))
        );
        let mut js = robot_joint_state();
        js.velocity.truncate(3);
        assert!(matches!(
            joint_state("b", &js, 1, 0, None),
            Err(FrameError::ShortArray {
                what: "velocity",
                ..
            })
        ));
        let mut js = robot_joint_state();
        js.position[2] = f64::NAN;
        assert!(matches!(
            joint_state("b", &js, 1, 0, None),
            Err(FrameError::NonFinite {
                joint: "arm_3_joint",
                ..
            })
        ));
    }

    #[test]
    fn missing_velocities_and_stamps_are_filled_in() {
        let mut js = robot_joint_state();
        js.velocity.clear();
        js.header.stamp = Time { secs: 0, nsecs: 0 };
        assert_eq!(stamp_or(&js.header, 5_000_000), (5_000_000, true));
        let first = joint_state("b", &js, 5_000_000, 0, None).unwrap();
        assert_eq!(first.velocity, [0.0; 7], "no previous state: at rest");
        for p in js.position.iter_mut() {
            *p += 0.01;
        }
        let next = joint_state("b", &js, 5_020_000, 1, Some(&first)).unwrap();
        for v in &next.velocity {
            assert!((v - 0.5).abs() < 1e-9, "0.01 rad in 20 ms: {v}");
        }
    }

    fn ros_image(width: u32, height: u32, step: u32, encoding: &str) -> sensor_msgs::Image {
        sensor_msgs::Image {
            header: std_msgs::Header::default(),
            height,
            width,
            encoding: encoding.into(),
            is_bigendian: 0,
            step,
            data: (0..step * height).map(|i| (i % 251) as u8).collect(),
        }
    }

    #[test]
    fn images_are_checked_and_rows_packed() {
        let small = ImageSize {
            width: 4,
            height: 3,
        };
        let out = image("b", &ros_image(4, 3, 12, "bgr8"), 1, 0, small).unwrap();
        assert_eq!((out.width, out.row_stride, out.size), (4, 12, 36));
        assert_eq!(out.encoding, "bgr8");
        let padded = ros_image(4, 3, 16, "rgb8");
        let out = image("b", &padded, 1, 0, small).unwrap();
        assert_eq!(out.data.len(), 36);
        assert_eq!(&out.data[12..24], &padded.data[16..28], "second row");
        assert_eq!(
            image("b", &ros_image(4, 3, 12, "mono16"), 1, 0, small),
            Err(FrameError::Encoding("mono16".into()))
        );
        assert!(matches!(
            image("b", &ros_image(5, 3, 15, "rgb8"), 1, 0, small),
            Err(FrameError::Size { width: 5, .. })
        ));
        assert!(matches!(
            image("b", &ros_image(4, 3, 8, "rgb8"), 1, 0, small),
            Err(FrameError::Step { step: 8, .. })
        ));
        let mut short = ros_image(4, 3, 12, "rgb8");
        short.data.truncate(20);
        assert_eq!(
            image("b", &short, 1, 0, small),
            Err(FrameError::Data { got: 20, need: 36 })
        );
    }

    #[test]
    fn jpeg_decodes_and_garbage_is_an_error() {
        let (w, h) = (64u16, 48u16);
        let rgb: Vec<u8> = (0..w as usize * h as usize)
            .flat_map(|i| [200, (i % 64) as u8 * 4, 30])
            .collect();
        let mut jpeg = Vec::new();
        jpeg_encoder::Encoder::new(&mut jpeg, 95)
            .encode(&rgb, w, h, jpeg_encoder::ColorType::Rgb)
            .unwrap();
        let size = ImageSize {
            width: 64,
            height: 48,
        };
        let mut msg = sensor_msgs::CompressedImage {
            header: std_msgs::Header::default(),
            format: "rgb8; jpeg compressed bgr8".into(),
            data: jpeg,
        };
        let out = compressed("b", &msg, 1, 3, size).unwrap();
        assert_eq!(
            (out.width, out.height, out.encoding.as_str()),
            (64, 48, "rgb8")
        );
        let err: u32 = out
            .data
            .iter()
            .zip(&rgb)
            .map(|(a, b)| u32::from(a.abs_diff(*b)))
            .max()
            .unwrap();
        assert!(err < 40, "JPEG at quality 95 stays close: {err}");
        assert!(matches!(
            compressed("b", &msg, 1, 3, ImageSize::TIAGO),
            Err(FrameError::Size { .. } | FrameError::Jpeg(_))
        ));
        msg.data.truncate(100);
        assert!(matches!(
            compressed("b", &msg, 1, 3, size),
            Err(FrameError::Jpeg(_))
        ));
        msg.data = vec![0xff; 1000];
        assert!(compressed("b", &msg, 1, 3, size).is_err());
        msg.format = "png".into();
        assert_eq!(
            compressed("b", &msg, 1, 3, size),
            Err(FrameError::Format("png".into()))
        );
    }

    #[test]
    fn trajectories_name_the_arm_joints_and_map_back() {
        let target = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7];
        let mut msg = arm_trajectory(target, 100_000);
        assert_eq!(msg.joint_names.len(), 7);
        assert_eq!(duration_us(&msg.points[0].time_from_start), 100_000);
        assert_eq!(arm_points(&msg).unwrap(), vec![(100_000, target.to_vec())]);
        msg.joint_names.reverse();
        msg.points[0].positions.reverse();
        assert_eq!(arm_points(&msg).unwrap()[0].1, target.to_vec());
        msg.joint_names[0] = "head_1_joint".into();
        assert_eq!(
            arm_points(&msg),
            Err(JointNamesError::Unknown("head_1_joint".into()))
        );
        msg.joint_names.truncate(0);
        assert_eq!(
            arm_points(&msg),
            Err(JointNamesError::Missing("arm_1_joint"))
        );
    }
}
