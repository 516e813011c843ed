//! The simulator's camera on a thread of its own: exposures of the world go in, the encoded
//! `CAMERA_RGB` and `SIM_TRUTH` of each come out, in order. What comes out depends on the
//! exposures only ([`sim::imager`]), so developing here instead of on the simulator's thread
//! changes no byte; it lets the simulator publish frame n and, while the actors work on it,
//! have frame n+1 drawn (`camera.latency_frames`).

use std::sync::mpsc::{self, Receiver, Sender};
use std::thread::JoinHandle;

use lcmtypes::selfother::Header;
use lcmtypes::{EncodeError, Message};
use sim::{Exposure, Imager};

/// One frame, developed and encoded.
pub struct Developed {
    /// The frame number (`header.seq` of both messages).
    pub frame: u64,
    /// `CAMERA_RGB`; `None` when the camera lost the frame (it is not to be published).
    pub image: Option<Vec<u8>>,
    /// `SIM_TRUTH` (published for lost frames too).
    pub truth: Vec<u8>,
}

/// Why the darkroom gave no frame.
#[derive(Debug, thiserror::Error)]
pub enum DarkroomError {
    #[error(transparent)]
    Encode(#[from] EncodeError),
    #[error("the simulator's imager thread stopped")]
    Gone,
    #[error("cannot start the simulator's imager thread: {0}")]
    Spawn(#[from] std::io::Error),
}

/// The imager thread and its two queues.
pub struct Darkroom {
    exposures: Option<Sender<Exposure>>,
    developed: Receiver<Result<Developed, EncodeError>>,
    /// Exposures sent and not yet taken back.
    pending: usize,
    thread: Option<JoinHandle<()>>,
}

/// The messages' header: the frame's capture time and number, whenever it is published.
fn header(e: &Exposure) -> Header {
    Header {
        utime: e.utime,
        seq: e.frame as i64,
        source: "sim".into(),
    }
}

fn develop(imager: &mut Imager, e: &Exposure) -> Result<Developed, EncodeError> {
    imager.develop(e);
    let image = match e.dropped {
        true => None,
        false => Some(imager.image_mut().encode_lcm(header(e))?),
    };
    Ok(Developed {
        frame: e.frame,
        image,
        truth: imager.truth().to_lcm(header(e)).encode()?,
    })
}

impl Darkroom {
    /// Starts the thread that develops with `imager`.
    pub fn start(mut imager: Imager) -> Result<Self, DarkroomError> {
        let (exposures, inbox) = mpsc::channel::<Exposure>();
        let (outbox, developed) = mpsc::channel();
        let thread = std::thread::Builder::new()
            .name("sim-imager".into())
            .spawn(move || {
                for e in inbox {
                    if outbox.send(develop(&mut imager, &e)).is_err() {
                        return;
                    }
                }
            })?;
        Ok(Self {
            exposures: Some(exposures),
            developed,
            pending: 0,
            thread: Some(thread),
        })
    }

    /// Hands `e` over to be developed (after every exposure handed over before).
    pub fn expose(&mut self, e: Exposure) -> Result<(), DarkroomError> {
        let tx = self.exposures.as_ref().ok_or(DarkroomError::Gone)?;
        tx.send(e).map_err(|_| DarkroomError::Gone)?;
        self.pending += 1;
        Ok(())
    }

    /// Exposures handed over and not yet taken back with [`Darkroom::take`].
    pub fn pending(&self) -> usize {
        self.pending
    }

    /// The oldest frame handed over, once developed (waits for it).
    pub fn take(&mut self) -> Result<Developed, DarkroomError> {
        let developed = self.developed.recv().map_err(|_| DarkroomError::Gone)?;
        self.pending -= 1;
        Ok(developed?)
    }
}

impl Drop for Darkroom {
    fn drop(&mut self) {
        // Closing the queue ends the thread's loop once it has finished the frame it is on.
        self.exposures = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sim::{SceneConfig, SceneKind, Sim};

    #[test]
    fn frames_developed_here_are_the_bytes_the_sim_renders_itself() {
        let config = SceneConfig::new(SceneKind::Mirror, 4);
        let mut reference = Sim::new(config.clone()).unwrap();
        let (mut world, imager) = Sim::new(config).unwrap().into_parts();
        let mut darkroom = Darkroom::start(imager).unwrap();
        for frame in 0..4 {
            for _ in 0..5 {
                reference.wave_command();
                reference.step();
                world.wave_command();
                world.step();
            }
            darkroom.expose(world.expose()).unwrap();
            reference.render();
            let seq_header = Header {
                utime: reference.utime(),
                seq: frame,
                source: "sim".into(),
            };
            let got = darkroom.take().unwrap();
            assert_eq!(got.frame, frame as u64);
            let want = reference
                .image()
                .to_lcm(seq_header.clone())
                .encode()
                .unwrap();
            assert!(got.image.as_deref() == Some(&want[..]), "frame {frame}");
            let truth = reference.truth().to_lcm(seq_header).encode().unwrap();
            assert_eq!(got.truth, truth);
        }
        assert_eq!(darkroom.pending(), 0);
    }
}
