//! Environmental disturbances acting on own ship: ocean current (uniform, optionally slowly
//! varying), wind drift (leeway proportional to the wind) and gusts. All randomness comes from
//! one seeded generator, so a seed fixes the whole history.
//!
//! Disturbances are sampled at the start of each decision interval and held over it: the drift
//! the dynamics integrate is then exactly the shift of the VCS over ground for that interval.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::bounds::{MAX_DURATION, MAX_SPEED, MAX_WIND, MIN_TIME_CONSTANT};
use crate::error::{Result, within};

/// How the current varies about its mean.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum CurrentVariation {
    /// A constant current.
    #[default]
    Constant,
    /// A tidal-like oscillation `amplitude * sin(2 pi t / period + phase)` with the phase drawn
    /// from the seed.
    Sinusoid {
        /// Oscillation amplitude per axis (m/s, east/north; within [`MAX_SPEED`]).
        amplitude: [f64; 2],
        /// Period (s, in `[MIN_TIME_CONSTANT, MAX_DURATION]`).
        period: f64,
    },
    /// An Ornstein-Uhlenbeck deviation per axis, starting at zero: stationary standard
    /// deviation `sigma`, correlation time `time_constant`.
    OrnsteinUhlenbeck {
        /// Stationary standard deviation per axis (m/s, at most [`MAX_SPEED`]).
        sigma: f64,
        /// Correlation time (s, in `[MIN_TIME_CONSTANT, MAX_DURATION]`).
        time_constant: f64,
    },
}

/// The ocean current.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CurrentConfig {
    /// Mean current: the water's velocity over ground (m/s, east/north; each within
    /// [`MAX_SPEED`]).
    pub velocity: [f64; 2],
    /// Variation about the mean.
    #[serde(default)]
    pub variation: CurrentVariation,
}

/// The wind and its effect on own ship.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindConfig {
    /// Mean wind as the air's velocity, i.e. the direction it blows *towards* (m/s,
    /// east/north; each within [`MAX_WIND`]); a wind reported "from the north" at 10 m/s is
    /// `[0, -10]`.
    pub velocity: [f64; 2],
    /// Leeway factor: own ship drifts at `leeway * wind` over ground. The default 0.03 is the
    /// few-percent leeway of small craft in search-and-rescue drift tables; large ships drift
    /// far less (about 0.005-0.01). In `[0, 1]`.
    pub leeway: f64,
    /// Gust standard deviation per axis (m/s, stationary; at most [`MAX_WIND`]).
    pub gust_sigma: f64,
    /// Gust correlation time (s, in `[MIN_TIME_CONSTANT, MAX_DURATION]`).
    pub gust_time_constant: f64,
}

impl Default for WindConfig {
    fn default() -> Self {
        Self {
            velocity: [0.0, 0.0],
            leeway: 0.03,
            gust_sigma: 0.0,
            gust_time_constant: 10.0,
        }
    }
}

/// All disturbances of a scenario. `Default` is calm water and no wind.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DisturbanceConfig {
    /// Ocean current.
    #[serde(default)]
    pub current: CurrentConfig,
    /// Wind.
    #[serde(default)]
    pub wind: WindConfig,
}

impl DisturbanceConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        const SPEED: &str = "must be finite and within 100 m/s in magnitude";
        const DURATION: &str = "must be in [1e-3, 1e6] s";
        let t = MIN_TIME_CONSTANT;
        const WIND: &str = "must be finite and within 150 m/s in magnitude";
        let (c, w) = (MAX_SPEED, MAX_WIND);
        within(
            "current.velocity[0]",
            self.current.velocity[0],
            -c,
            c,
            SPEED,
        )?;
        within(
            "current.velocity[1]",
            self.current.velocity[1],
            -c,
            c,
            SPEED,
        )?;
        match self.current.variation {
            CurrentVariation::Constant => {}
            CurrentVariation::Sinusoid { amplitude, period } => {
                within("current.variation.amplitude[0]", amplitude[0], -c, c, SPEED)?;
                within("current.variation.amplitude[1]", amplitude[1], -c, c, SPEED)?;
                within(
                    "current.variation.period",
                    period,
                    t,
                    MAX_DURATION,
                    DURATION,
                )?;
            }
            CurrentVariation::OrnsteinUhlenbeck {
                sigma,
                time_constant,
            } => {
                within(
                    "current.variation.sigma",
                    sigma,
                    0.0,
                    c,
                    "must be finite, >= 0 and at most 100 m/s",
                )?;
                within(
                    "current.variation.time_constant",
                    time_constant,
                    t,
                    MAX_DURATION,
                    DURATION,
                )?;
            }
        }
        within("wind.velocity[0]", self.wind.velocity[0], -w, w, WIND)?;
        within("wind.velocity[1]", self.wind.velocity[1], -w, w, WIND)?;
        within(
            "wind.leeway",
            self.wind.leeway,
            0.0,
            1.0,
            "must be in [0, 1]",
        )?;
        within(
            "wind.gust_sigma",
            self.wind.gust_sigma,
            0.0,
            w,
            "must be finite, >= 0 and at most 150 m/s",
        )?;
        within(
            "wind.gust_time_constant",
            self.wind.gust_time_constant,
            t,
            MAX_DURATION,
            DURATION,
        )
    }
}

/// The disturbance state of one episode.
#[derive(Debug, Clone)]
pub struct Disturbance {
    config: DisturbanceConfig,
    rng: Xoshiro256PlusPlus,
    time: f64,
    phase: f64,
    current_deviation: Vec2,
    gust: Vec2,
}

fn vec(a: [f64; 2]) -> Vec2 {
    Vec2::new(a[0], a[1])
}

/// One exact Ornstein-Uhlenbeck step of both axes: decay by `exp(-dt / tau)` and add the
/// innovation that keeps the stationary standard deviation at `sigma`.
fn ou_step(x: Vec2, sigma: f64, tau: f64, dt: f64, rng: &mut Xoshiro256PlusPlus) -> Vec2 {
    let a = (-dt / tau).exp();
    let s = sigma * (1.0 - a * a).sqrt();
    let n = Vec2::new(rng.sample(StandardNormal), rng.sample(StandardNormal));
    x * a + n * s
}

impl Disturbance {
    /// A disturbance history fixed by `seed`. Gusts start from their stationary distribution;
    /// a varying current starts at its mean (Ornstein-Uhlenbeck) or at its seeded phase.
    pub fn new(config: DisturbanceConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let phase = rng.random::<f64>() * std::f64::consts::TAU;
        let gs = config.wind.gust_sigma;
        let gust = Vec2::new(
            rng.sample::<f64, _>(StandardNormal),
            rng.sample(StandardNormal),
        ) * gs;
        Ok(Self {
            config,
            rng,
            time: 0.0,
            phase,
            current_deviation: Vec2::zeros(),
            gust,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &DisturbanceConfig {
        &self.config
    }

    /// Time since the start (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The current now: the water's velocity over ground (m/s).
    pub fn current(&self) -> Vec2 {
        let mean = vec(self.config.current.velocity);
        match self.config.current.variation {
            CurrentVariation::Constant => mean,
            CurrentVariation::Sinusoid { amplitude, period } => {
                let w = std::f64::consts::TAU * self.time / period + self.phase;
                mean + vec(amplitude) * w.sin()
            }
            CurrentVariation::OrnsteinUhlenbeck { .. } => mean + self.current_deviation,
        }
    }

    /// The wind now, mean plus gust (m/s, direction it blows towards).
    pub fn wind(&self) -> Vec2 {
        vec(self.config.wind.velocity) + self.gust
    }

    /// The gust component of the wind now (m/s).
    pub fn gust(&self) -> Vec2 {
        self.gust
    }

    /// Own ship's drift over ground now: current plus leeway times wind (m/s). This is what
    /// [`crate::advance`] takes and what shifts the VCS over ground.
    pub fn drift(&self) -> Vec2 {
        self.current() + self.wind() * self.config.wind.leeway
    }

    /// Advances the random processes by `dt` seconds (exact discretisation, so the statistics
    /// do not depend on the step). Allocation-free.
    pub fn advance(&mut self, dt: f64) {
        if dt.is_nan() || dt <= 0.0 {
            return;
        }
        let w = self.config.wind;
        if w.gust_sigma > 0.0 {
            self.gust = ou_step(
                self.gust,
                w.gust_sigma,
                w.gust_time_constant,
                dt,
                &mut self.rng,
            );
        }
        if let CurrentVariation::OrnsteinUhlenbeck {
            sigma,
            time_constant,
        } = self.config.current.variation
        {
            self.current_deviation = ou_step(
                self.current_deviation,
                sigma,
                time_constant,
                dt,
                &mut self.rng,
            );
        }
        self.time += dt;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Command, VesselPreset, VesselState, advance};

    #[test]
    fn drift_under_a_pure_current_is_analytic() {
        let current = [0.4, -0.3];
        let config = DisturbanceConfig {
            current: CurrentConfig {
                velocity: current,
                variation: CurrentVariation::Constant,
            },
            ..Default::default()
        };
        let mut d = Disturbance::new(config, 1).unwrap();
        let p = VesselPreset::usv();
        let start = VesselState::new(Vec2::new(10.0, 20.0), 0.7, 2.5);
        let mut s = start;
        let dt = 2.0;
        for _ in 0..50 {
            s = advance(&p, &s, &Command::hold(&s), dt, d.drift()).unwrap();
            d.advance(dt);
        }
        let t = 100.0;
        let want = start.position + (start.velocity_through_water() + vec(current)) * t;
        assert!(
            (s.position - want).norm() < 1e-9,
            "{:?} vs {want:?}",
            s.position
        );
        // A vessel at rest drifts with the water.
        let rest = VesselState::new(Vec2::zeros(), 0.0, 0.0);
        let out = advance(&p, &rest, &Command::hold(&rest), 30.0, vec(current)).unwrap();
        assert!((out.position - vec(current) * 30.0).norm() < 1e-12);
    }

    #[test]
    fn drift_while_manoeuvring_adds_the_current_displacement() {
        // The current adds c * t to the track through the water, whatever the manoeuvre.
        let p = VesselPreset::usv();
        let c = Vec2::new(-0.5, 0.2);
        let s = VesselState::new(Vec2::zeros(), 0.0, 3.0);
        let cmd = Command {
            speed: 3.5,
            heading: 0.4,
        };
        let still = advance(&p, &s, &cmd, 3.0, Vec2::zeros()).unwrap();
        let moved = advance(&p, &s, &cmd, 3.0, c).unwrap();
        assert!((moved.position - still.position - c * 3.0).norm() < 1e-12);
        assert_eq!(moved.heading, still.heading);
    }

    #[test]
    fn leeway_is_proportional_to_the_wind() {
        let config = DisturbanceConfig {
            wind: WindConfig {
                velocity: [0.0, -10.0],
                leeway: 0.03,
                ..Default::default()
            },
            ..Default::default()
        };
        let d = Disturbance::new(config, 2).unwrap();
        assert!((d.drift() - Vec2::new(0.0, -0.3)).norm() < 1e-15);
    }

    fn gusty(sigma: f64, tau: f64) -> DisturbanceConfig {
        DisturbanceConfig {
            wind: WindConfig {
                velocity: [5.0, 0.0],
                leeway: 0.03,
                gust_sigma: sigma,
                gust_time_constant: tau,
            },
            ..Default::default()
        }
    }

    #[test]
    fn gust_statistics_match_the_process() {
        let (sigma, tau, dt) = (2.0, 10.0, 1.0);
        let mut d = Disturbance::new(gusty(sigma, tau), 3).unwrap();
        let n = 200_000;
        let (mut sum, mut sum2, mut lag) = (0.0, 0.0, 0.0);
        let mut prev = d.gust().x;
        for _ in 0..n {
            d.advance(dt);
            let g = d.gust().x;
            sum += g;
            sum2 += g * g;
            lag += g * prev;
            prev = g;
        }
        let mean = sum / n as f64;
        let var = sum2 / n as f64 - mean * mean;
        // Correlated samples: the mean's standard error is about sigma sqrt(2 tau / (n dt)).
        assert!(mean.abs() < 0.1, "mean {mean}");
        assert!(
            (var.sqrt() - sigma).abs() < 0.05 * sigma,
            "std {}",
            var.sqrt()
        );
        let rho = (lag / n as f64 - mean * mean) / var;
        assert!(
            (rho - (-dt / tau).exp()).abs() < 0.02,
            "lag-1 correlation {rho}"
        );
        // The wind is the mean plus the gust.
        assert!((d.wind() - Vec2::new(5.0, 0.0) - d.gust()).norm() < 1e-15);
    }

    #[test]
    fn varying_currents() {
        let config = DisturbanceConfig {
            current: CurrentConfig {
                velocity: [0.5, 0.0],
                variation: CurrentVariation::Sinusoid {
                    amplitude: [0.0, 0.3],
                    period: 600.0,
                },
            },
            ..Default::default()
        };
        let mut d = Disturbance::new(config, 4).unwrap();
        let c0 = d.current();
        let mut max_dev: f64 = 0.0;
        for _ in 0..600 {
            d.advance(1.0);
            assert_eq!(d.current().x, 0.5);
            max_dev = max_dev.max((d.current().y).abs());
        }
        assert!(max_dev <= 0.3 && max_dev > 0.29);
        assert!((d.current() - c0).norm() < 1e-9, "one full period");
        let config = DisturbanceConfig {
            current: CurrentConfig {
                velocity: [0.5, 0.0],
                variation: CurrentVariation::OrnsteinUhlenbeck {
                    sigma: 0.1,
                    time_constant: 300.0,
                },
            },
            ..Default::default()
        };
        let mut d = Disturbance::new(config, 5).unwrap();
        assert_eq!(d.current(), Vec2::new(0.5, 0.0));
        let mut steps = 0.0;
        for _ in 0..20 {
            let before = d.current();
            d.advance(1.0);
            steps += (d.current() - before).norm();
        }
        assert!(
            steps > 0.0 && steps / 20.0 < 0.05,
            "slowly varying: {steps}"
        );
    }

    #[test]
    fn same_seed_same_history_bit_for_bit() {
        let run = |seed| {
            let mut d = Disturbance::new(gusty(1.5, 5.0), seed).unwrap();
            let mut out = Vec::new();
            for _ in 0..100 {
                d.advance(0.5);
                out.push(d.drift().x.to_bits());
                out.push(d.drift().y.to_bits());
            }
            out
        };
        assert_eq!(run(9), run(9));
        assert_ne!(run(9), run(10));
    }

    #[test]
    fn config_serde_and_validation() {
        let c = DisturbanceConfig {
            current: CurrentConfig {
                velocity: [0.2, 0.1],
                variation: CurrentVariation::OrnsteinUhlenbeck {
                    sigma: 0.05,
                    time_constant: 200.0,
                },
            },
            wind: WindConfig {
                gust_sigma: 1.0,
                ..Default::default()
            },
        };
        let s = serde_json::to_string(&c).unwrap();
        assert_eq!(serde_json::from_str::<DisturbanceConfig>(&s).unwrap(), c);
        let calm: DisturbanceConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(calm, DisturbanceConfig::default());
        assert!(serde_json::from_str::<DisturbanceConfig>(r#"{"waves": 1}"#).is_err());
        let bad_variation = r#"{"current": {"velocity": [0, 0],
            "variation": {"kind": "sinusoid", "amplitude": [0, 1], "period": 60, "x": 1}}}"#;
        assert!(serde_json::from_str::<DisturbanceConfig>(bad_variation).is_err());
        let mut bad = c;
        bad.wind.gust_time_constant = 0.0;
        assert!(matches!(
            Disturbance::new(bad, 0),
            Err(crate::SimError::Invalid {
                field: "wind.gust_time_constant",
                ..
            })
        ));
    }
}
