//! The Go2 base as a unicycle: planar position, heading, forward speed and turn rate.

/// Unicycle state: position (m) and heading (rad, counter-clockwise from +x).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct State {
    /// x in metres, world frame.
    pub x: f64,
    /// y in metres, world frame.
    pub y: f64,
    /// Heading in radians.
    pub theta: f64,
}

/// Unicycle input: forward speed (m/s) and turn rate (rad/s).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Input {
    /// Forward speed.
    pub v: f64,
    /// Turn rate.
    pub omega: f64,
}

impl State {
    /// The state after holding `u` for `dt` seconds (exact arc integration).
    pub fn step(self, u: Input, dt: f64) -> State {
        let theta = self.theta + u.omega * dt;
        let (x, y) = if u.omega.abs() > 1e-9 {
            let r = u.v / u.omega;
            (
                self.x + r * (theta.sin() - self.theta.sin()),
                self.y - r * (theta.cos() - self.theta.cos()),
            )
        } else {
            (
                self.x + u.v * dt * self.theta.cos(),
                self.y + u.v * dt * self.theta.sin(),
            )
        };
        State {
            x,
            y,
            theta: wrap(theta),
        }
    }

    /// Position as a pair.
    pub fn position(&self) -> [f64; 2] {
        [self.x, self.y]
    }
}

/// An angle wrapped into (−π, π].
pub fn wrap(a: f64) -> f64 {
    let t = std::f64::consts::TAU;
    let mut w = a.rem_euclid(t);
    if w > std::f64::consts::PI {
        w -= t;
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quarter_turn_at_unit_speed_ends_on_the_unit_circle() {
        let s = State {
            x: 0.0,
            y: 0.0,
            theta: 0.0,
        };
        let half_pi = std::f64::consts::FRAC_PI_2;
        let e = s.step(Input { v: 1.0, omega: 1.0 }, half_pi);
        assert!((e.x - 1.0).abs() < 1e-12 && (e.y - 1.0).abs() < 1e-12);
        assert!((e.theta - half_pi).abs() < 1e-12);
    }

    #[test]
    fn wrapping_keeps_angles_in_the_half_open_interval() {
        assert!((wrap(3.0 * std::f64::consts::PI) - std::f64::consts::PI).abs() < 1e-12);
        assert!((wrap(-0.5) + 0.5).abs() < 1e-12);
    }
}
