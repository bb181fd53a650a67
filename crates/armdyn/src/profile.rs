//! Prescribed joint-angle profiles with analytic first and second derivatives.
//!
//! Used by the simulation (docs/conventions.md §8) and the virtual lab. Angles are given in degrees in
//! configuration files and returned in radians.

use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// An angle as a function of time.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Profile {
    /// A constant angle.
    Constant {
        /// The angle, degrees.
        value_deg: f64,
    },
    /// `from → to → from` over one `period_s`, starting at `start_s` (the formula holds on the
    /// closed interval, so the acceleration at its ends is the motion law's, not 0):
    /// `θ(t) = from + (to − from)·(1 − cos(2π(t − start)/period))/2`, `from` outside.
    Cosine {
        /// Angle at the start and end, degrees.
        from_deg: f64,
        /// Angle at mid-period, degrees.
        to_deg: f64,
        /// Duration of the whole excursion, s.
        period_s: f64,
        /// Start time, s.
        #[serde(default)]
        start_s: f64,
    },
    /// `θ(t) = offset + amplitude·sin(2π t/period + phase)` for all t (smooth everywhere).
    Sine {
        /// Mean angle, degrees.
        #[serde(default)]
        offset_deg: f64,
        /// Amplitude, degrees.
        amplitude_deg: f64,
        /// Period, s.
        period_s: f64,
        /// Phase, degrees.
        #[serde(default)]
        phase_deg: f64,
    },
    /// A minimum-jerk transition `from → to` over `duration_s` from `start_s` (Flash & Hogan
    /// 1985: `θ = from + (to − from)(10τ³ − 15τ⁴ + 6τ⁵)`), then, if `return_s` is given, the
    /// same transition back starting at `return_s`.
    MinimumJerk {
        /// Initial angle, degrees.
        from_deg: f64,
        /// Final angle, degrees.
        to_deg: f64,
        /// Duration of one transition, s.
        duration_s: f64,
        /// Start of the first transition, s.
        #[serde(default)]
        start_s: f64,
        /// Start of the return transition, s (none if absent).
        #[serde(default)]
        return_s: Option<f64>,
    },
    /// Samples interpolated by a natural cubic spline (C² continuous; constant outside the
    /// table, with zero velocity and acceleration).
    Table {
        /// Sample times, s, strictly increasing.
        time_s: Vec<f64>,
        /// Angles, degrees.
        value_deg: Vec<f64>,
    },
}

/// An invalid profile.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ProfileError {
    /// A non-finite number.
    #[error("{0} is not a finite number")]
    NonFinite(&'static str),
    /// A duration that is not positive.
    #[error("{0} must be positive")]
    NonPositive(&'static str),
    /// A bad table.
    #[error("table: {0}")]
    Table(String),
}

/// Angle, angular velocity and angular acceleration at one instant (rad, rad/s, rad/s²).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct AngleState {
    /// Angle, rad.
    pub angle: f64,
    /// First derivative, rad/s.
    pub velocity: f64,
    /// Second derivative, rad/s².
    pub acceleration: f64,
}

/// A profile checked and prepared for evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedProfile {
    profile: Profile,
    // Tables: the samples in radians and the natural spline's second derivatives at them.
    spline_y: Vec<f64>,
    spline_m: Vec<f64>,
}

impl Profile {
    /// Checks the profile and precomputes what evaluation needs.
    pub fn prepare(&self) -> Result<PreparedProfile, ProfileError> {
        let finite = |v: f64, what: &'static str| {
            if v.is_finite() {
                Ok(())
            } else {
                Err(ProfileError::NonFinite(what))
            }
        };
        let positive = |v: f64, what: &'static str| {
            finite(v, what)?;
            if v > 0.0 {
                Ok(())
            } else {
                Err(ProfileError::NonPositive(what))
            }
        };
        let (mut spline_y, mut spline_m) = (Vec::new(), Vec::new());
        match self {
            Profile::Constant { value_deg } => finite(*value_deg, "value_deg")?,
            Profile::Cosine {
                from_deg,
                to_deg,
                period_s,
                start_s,
            } => {
                finite(*from_deg, "from_deg")?;
                finite(*to_deg, "to_deg")?;
                finite(*start_s, "start_s")?;
                positive(*period_s, "period_s")?;
            }
            Profile::Sine {
                offset_deg,
                amplitude_deg,
                period_s,
                phase_deg,
            } => {
                finite(*offset_deg, "offset_deg")?;
                finite(*amplitude_deg, "amplitude_deg")?;
                finite(*phase_deg, "phase_deg")?;
                positive(*period_s, "period_s")?;
            }
            Profile::MinimumJerk {
                from_deg,
                to_deg,
                duration_s,
                start_s,
                return_s,
            } => {
                finite(*from_deg, "from_deg")?;
                finite(*to_deg, "to_deg")?;
                finite(*start_s, "start_s")?;
                positive(*duration_s, "duration_s")?;
                if let Some(r) = return_s {
                    finite(*r, "return_s")?;
                    if *r < start_s + duration_s {
                        return Err(ProfileError::Table(format!(
                            "return_s = {r} starts before the first transition ends ({})",
                            start_s + duration_s
                        )));
                    }
                }
            }
            Profile::Table { time_s, value_deg } => {
                if time_s.len() != value_deg.len() {
                    return Err(ProfileError::Table(format!(
                        "{} times but {} values",
                        time_s.len(),
                        value_deg.len()
                    )));
                }
                if time_s.len() < 2 {
                    return Err(ProfileError::Table("needs at least two samples".into()));
                }
                for (k, (t, v)) in time_s.iter().zip(value_deg).enumerate() {
                    if !t.is_finite() || !v.is_finite() {
                        return Err(ProfileError::Table(format!("row {k} is not finite")));
                    }
                    if k > 0 && *t <= time_s[k - 1] {
                        return Err(ProfileError::Table(format!(
                            "times must increase strictly (row {k}: {t} after {})",
                            time_s[k - 1]
                        )));
                    }
                }
                spline_y = value_deg.iter().map(|d| d.to_radians()).collect();
                spline_m = natural_spline_second_derivatives(time_s, &spline_y);
            }
        }
        Ok(PreparedProfile {
            profile: self.clone(),
            spline_y,
            spline_m,
        })
    }
}

impl PreparedProfile {
    /// The angle and its derivatives at time `t` (s).
    pub fn eval(&self, t: f64) -> AngleState {
        match &self.profile {
            Profile::Constant { value_deg } => AngleState {
                angle: value_deg.to_radians(),
                ..AngleState::default()
            },
            Profile::Cosine {
                from_deg,
                to_deg,
                period_s,
                start_s,
            } => {
                let (a, d) = (from_deg.to_radians(), (to_deg - from_deg).to_radians());
                let tau = t - start_s;
                if !(0.0..=*period_s).contains(&tau) {
                    return AngleState {
                        angle: a,
                        ..AngleState::default()
                    };
                }
                let w = 2.0 * PI / period_s;
                let (s, c) = (w * tau).sin_cos();
                AngleState {
                    angle: a + d * (1.0 - c) / 2.0,
                    velocity: d * w * s / 2.0,
                    acceleration: d * w * w * c / 2.0,
                }
            }
            Profile::Sine {
                offset_deg,
                amplitude_deg,
                period_s,
                phase_deg,
            } => {
                let w = 2.0 * PI / period_s;
                let (s, c) = (w * t + phase_deg.to_radians()).sin_cos();
                let a = amplitude_deg.to_radians();
                AngleState {
                    angle: offset_deg.to_radians() + a * s,
                    velocity: a * w * c,
                    acceleration: -a * w * w * s,
                }
            }
            Profile::MinimumJerk {
                from_deg,
                to_deg,
                duration_s,
                start_s,
                return_s,
            } => {
                let (a, b) = (from_deg.to_radians(), to_deg.to_radians());
                match return_s {
                    Some(r) if t >= *r => minimum_jerk(b, a, *duration_s, t - r),
                    _ => minimum_jerk(a, b, *duration_s, t - start_s),
                }
            }
            Profile::Table { time_s, .. } => spline_eval(time_s, &self.spline_y, &self.spline_m, t),
        }
    }
}

/// Minimum-jerk transition from `a` to `b` over `duration`, at time `tau` from its start.
fn minimum_jerk(a: f64, b: f64, duration: f64, tau: f64) -> AngleState {
    if tau <= 0.0 {
        return AngleState {
            angle: a,
            ..AngleState::default()
        };
    }
    if tau >= duration {
        return AngleState {
            angle: b,
            ..AngleState::default()
        };
    }
    let s = tau / duration;
    let d = b - a;
    let (s2, s3) = (s * s, s * s * s);
    AngleState {
        angle: a + d * (10.0 * s3 - 15.0 * s3 * s + 6.0 * s3 * s2),
        velocity: d * (30.0 * s2 - 60.0 * s3 + 30.0 * s2 * s2) / duration,
        acceleration: d * (60.0 * s - 180.0 * s2 + 120.0 * s3) / (duration * duration),
    }
}

/// Second derivatives at the knots of the natural cubic spline through `(x, y)` (tridiagonal
/// system solved by the Thomas algorithm; Press et al., Numerical Recipes §3.3).
fn natural_spline_second_derivatives(x: &[f64], y: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let mut c = vec![0.0; n];
    let mut d = vec![0.0; n];
    for i in 1..n - 1 {
        let h0 = x[i] - x[i - 1];
        let h1 = x[i + 1] - x[i];
        let a = h0 / 6.0;
        let b = (h0 + h1) / 3.0;
        let cc = h1 / 6.0;
        let r = (y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0;
        let denom = b - a * c[i - 1];
        c[i] = cc / denom;
        d[i] = (r - a * d[i - 1]) / denom;
    }
    for i in (1..n - 1).rev() {
        m[i] = d[i] - c[i] * m[i + 1];
    }
    m
}

fn spline_eval(x: &[f64], y: &[f64], m: &[f64], t: f64) -> AngleState {
    let n = x.len();
    if t <= x[0] {
        return AngleState {
            angle: y[0],
            ..AngleState::default()
        };
    }
    if t >= x[n - 1] {
        return AngleState {
            angle: y[n - 1],
            ..AngleState::default()
        };
    }
    let i = x
        .partition_point(|&xi| xi <= t)
        .saturating_sub(1)
        .min(n - 2);
    let h = x[i + 1] - x[i];
    let a = (x[i + 1] - t) / h;
    let b = (t - x[i]) / h;
    AngleState {
        angle: a * y[i]
            + b * y[i + 1]
            + ((a * a * a - a) * m[i] + (b * b * b - b) * m[i + 1]) * h * h / 6.0,
        velocity: (y[i + 1] - y[i]) / h - (3.0 * a * a - 1.0) / 6.0 * h * m[i]
            + (3.0 * b * b - 1.0) / 6.0 * h * m[i + 1],
        acceleration: a * m[i] + b * m[i + 1],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences of the angle agree with the analytic derivatives.
    fn check_derivatives(p: &PreparedProfile, times: &[f64], tol: f64) {
        let h = 1e-5;
        for &t in times {
            let s = p.eval(t);
            let (a, b) = (p.eval(t - h), p.eval(t + h));
            let v = (b.angle - a.angle) / (2.0 * h);
            let acc = (b.velocity - a.velocity) / (2.0 * h);
            assert!(
                (v - s.velocity).abs() < tol,
                "t={t}: velocity {v} vs {}",
                s.velocity
            );
            assert!(
                (acc - s.acceleration).abs() < tol,
                "t={t}: acceleration {acc} vs {}",
                s.acceleration
            );
        }
    }

    #[test]
    fn cosine_matches_the_seed_motion_law() {
        let p = Profile::Cosine {
            from_deg: 0.0,
            to_deg: 150.0,
            period_s: 4.0,
            start_s: 0.0,
        }
        .prepare()
        .unwrap();
        assert!((p.eval(2.0).angle - 150f64.to_radians()).abs() < 1e-12);
        // θ''(0) = 75°·(2π/4)² (reference meta: thetaddot at t=0 = 3.22982048753 rad/s²).
        assert!((p.eval(1e-12).acceleration - 3.22982048753).abs() < 1e-9);
        check_derivatives(&p, &[0.3, 1.0, 2.5, 3.9], 1e-6);
    }

    #[test]
    fn sine_derivatives() {
        let p = Profile::Sine {
            offset_deg: 5.0,
            amplitude_deg: 20.0,
            period_s: 1.3,
            phase_deg: 30.0,
        }
        .prepare()
        .unwrap();
        assert!((p.eval(0.0).angle - (5.0f64 + 10.0).to_radians()).abs() < 1e-12);
        check_derivatives(&p, &[0.0, 0.4, 2.2], 1e-6);
    }

    #[test]
    fn minimum_jerk_is_smooth_and_returns() {
        let p = Profile::MinimumJerk {
            from_deg: 10.0,
            to_deg: 90.0,
            duration_s: 1.0,
            start_s: 0.5,
            return_s: Some(2.0),
        }
        .prepare()
        .unwrap();
        assert!((p.eval(1.5).angle - 90f64.to_radians()).abs() < 1e-12);
        assert!((p.eval(3.5).angle - 10f64.to_radians()).abs() < 1e-12);
        assert!((p.eval(1.0).angle - 50f64.to_radians()).abs() < 1e-12); // symmetric midpoint
        check_derivatives(&p, &[0.6, 0.9, 1.2, 2.3, 2.8], 1e-5);
    }

    #[test]
    fn table_spline_interpolates_and_differentiates() {
        let time_s: Vec<f64> = (0..21).map(|k| k as f64 * 0.1).collect();
        let value_deg: Vec<f64> = time_s.iter().map(|t| 30.0 * (2.0 * t).sin()).collect();
        let p = Profile::Table {
            time_s: time_s.clone(),
            value_deg: value_deg.clone(),
        }
        .prepare()
        .unwrap();
        for (t, v) in time_s.iter().zip(&value_deg) {
            assert!((p.eval(*t).angle - v.to_radians()).abs() < 1e-12);
        }
        // Interior accuracy against the underlying function (h = 0.1 s).
        let t = 1.03;
        assert!((p.eval(t).angle - (30.0 * (2.0 * t).sin()).to_radians()).abs() < 1e-4);
        assert!((p.eval(t).velocity - (60.0 * (2.0 * t).cos()).to_radians()).abs() < 5e-3);
        check_derivatives(&p, &[0.55, 1.23, 1.77], 1e-5);
    }

    #[test]
    fn bad_profiles_are_refused() {
        assert!(
            Profile::Cosine {
                from_deg: 0.0,
                to_deg: 1.0,
                period_s: 0.0,
                start_s: 0.0
            }
            .prepare()
            .is_err()
        );
        assert!(
            Profile::Constant {
                value_deg: f64::NAN
            }
            .prepare()
            .is_err()
        );
        let e = Profile::Table {
            time_s: vec![0.0, 0.0],
            value_deg: vec![1.0, 2.0],
        }
        .prepare()
        .unwrap_err();
        assert!(e.to_string().contains("increase"), "{e}");
        let e = Profile::Table {
            time_s: vec![0.0, 1.0],
            value_deg: vec![1.0],
        }
        .prepare()
        .unwrap_err();
        assert!(e.to_string().contains("2 times but 1 values"), "{e}");
    }

    #[test]
    fn toml_forms_parse_and_unknown_keys_are_rejected() {
        #[derive(Deserialize)]
        struct W {
            p: Profile,
        }
        let w: W =
            toml::from_str("p = { kind = \"cosine\", from_deg = 0, to_deg = 150, period_s = 4 }")
                .unwrap();
        assert!(matches!(w.p, Profile::Cosine { .. }));
        let e = toml::from_str::<W>("p = { kind = \"constant\", value_dge = 3 }")
            .err()
            .unwrap();
        assert!(e.to_string().contains("value_dge"), "{e}");
    }
}
