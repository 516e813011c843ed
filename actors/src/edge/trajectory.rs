//! What a position trajectory controller (ROS's `JointTrajectoryController`, TIAGo's
//! `arm_controller`) does with a `trajectory_msgs/JointTrajectory`: from where the joints are
//! when it arrives, through each point at its `time_from_start`, then hold the last point.
//! A new trajectory replaces the one in force, starting from the present position. The fake
//! TIAGo samples it every physics tick. Time is µs on the controller's clock.

/// One trajectory in force.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// (time, positions) knots; the first is where the joints were at the start.
    knots: Vec<(i64, [f64; 7])>,
}

/// Why a trajectory is refused (the controller keeps the one in force).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    #[error("the trajectory has no points")]
    Empty,
    #[error("point {0} has {1} positions for 7 joints")]
    WrongLength(usize, usize),
    #[error("point {0} has a non-finite position")]
    NonFinite(usize),
    #[error("point {0}'s time_from_start does not increase")]
    TimeGoesBack(usize),
}

impl Trajectory {
    /// Holds `q` from now on.
    pub fn hold(now_us: i64, q: [f64; 7]) -> Self {
        Self {
            knots: vec![(now_us, q)],
        }
    }

    /// Starts at `now_us` from `q` and passes through `points` (time from start µs,
    /// positions in arm_1 … arm_7 order).
    pub fn new(
        now_us: i64,
        q: [f64; 7],
        points: &[(i64, Vec<f64>)],
    ) -> Result<Self, TrajectoryError> {
        if points.is_empty() {
            return Err(TrajectoryError::Empty);
        }
        let mut knots = vec![(now_us, q)];
        for (i, (t, p)) in points.iter().enumerate() {
            let p: [f64; 7] = p
                .as_slice()
                .try_into()
                .map_err(|_| TrajectoryError::WrongLength(i, p.len()))?;
            if p.iter().any(|v| !v.is_finite()) {
                return Err(TrajectoryError::NonFinite(i));
            }
            let at = now_us.saturating_add((*t).max(0));
            if at < knots[knots.len() - 1].0 {
                return Err(TrajectoryError::TimeGoesBack(i));
            }
            knots.push((at, p));
        }
        Ok(Self { knots })
    }

    /// The commanded positions at `t_us`: linear between knots, the last point after the end.
    pub fn sample(&self, t_us: i64) -> [f64; 7] {
        let (t0, q0) = self.knots[0];
        if t_us <= t0 {
            return q0;
        }
        for w in self.knots.windows(2) {
            let ((ta, a), (tb, b)) = (w[0], w[1]);
            if t_us <= tb {
                if tb == ta {
                    return b;
                }
                let s = (t_us - ta) as f64 / (tb - ta) as f64;
                return std::array::from_fn(|i| a[i] + s * (b[i] - a[i]));
            }
        }
        self.knots[self.knots.len() - 1].1
    }

    /// When the last point is reached, µs.
    pub fn end(&self) -> i64 {
        self.knots[self.knots.len() - 1].0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn passes_through_each_point_then_holds_the_last() {
        let q = [0.0; 7];
        let t = Trajectory::new(
            1_000,
            q,
            &[(100_000, vec![1.0; 7]), (300_000, vec![-1.0; 7])],
        )
        .unwrap();
        assert_eq!(t.sample(0), q, "before the start: where it was");
        assert_eq!(t.sample(51_000), [0.5; 7]);
        assert_eq!(t.sample(101_000), [1.0; 7]);
        assert_eq!(t.sample(201_000), [0.0; 7]);
        assert_eq!(t.sample(301_000), [-1.0; 7]);
        assert_eq!(t.sample(10_000_000), [-1.0; 7], "holds the last point");
        assert_eq!(t.end(), 301_000);
        assert_eq!(Trajectory::hold(5, [2.0; 7]).sample(99), [2.0; 7]);
    }

    #[test]
    fn bad_trajectories_are_refused() {
        let q = [0.0; 7];
        assert_eq!(Trajectory::new(0, q, &[]), Err(TrajectoryError::Empty));
        assert_eq!(
            Trajectory::new(0, q, &[(1, vec![0.0; 6])]),
            Err(TrajectoryError::WrongLength(0, 6))
        );
        let mut nan = vec![0.0; 7];
        nan[3] = f64::NAN;
        assert_eq!(
            Trajectory::new(0, q, &[(1, nan)]),
            Err(TrajectoryError::NonFinite(0))
        );
        assert_eq!(
            Trajectory::new(0, q, &[(10, vec![0.0; 7]), (5, vec![0.0; 7])]),
            Err(TrajectoryError::TimeGoesBack(1))
        );
    }
}
