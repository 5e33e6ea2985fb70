//! What own ship perceives of the other ships: position and velocity with Gaussian noise, a
//! maximum detection range and random dropout. The shield and the observations use what is
//! sensed (through the tracks of [`crate::vessel::track`] when [`SensorConfig::tracking`] is
//! set); collision checks use the truth.

use rand::rngs::Xoshiro256PlusPlus;
use rand::{RngExt, SeedableRng};
use rand_distr::StandardNormal;
use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::bounds::{MAX_POSITION_SIGMA, MAX_RANGE, MAX_SPEED};
use crate::error::{Result, positive_within, probability, within};
use crate::vessel::track::TrackConfig;

/// Sensor model. `Default` is a perfect sensor (no noise, unlimited range, no dropout), used
/// by the canonical scenarios; [`SensorConfig::rough`] is the noisy variant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorConfig {
    /// Maximum detection range (m, centre to centre, on the true range; at most [`MAX_RANGE`]);
    /// `None` is unlimited.
    #[serde(default)]
    pub range: Option<f64>,
    /// Standard deviation of the position error per axis (m, at most [`MAX_POSITION_SIGMA`]).
    #[serde(default)]
    pub position_sigma: f64,
    /// Standard deviation of the velocity error per axis (m/s, at most [`MAX_SPEED`]).
    #[serde(default)]
    pub velocity_sigma: f64,
    /// Probability that a ship within range is missed in a given step.
    #[serde(default)]
    pub dropout: f64,
    /// Contact tracking over the detections (`None`: the raw detections, each step on its
    /// own; a missed ship is then absent for that step).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tracking: Option<TrackConfig>,
}

impl SensorConfig {
    /// A rough harbour sensor: 1.5 km range, 5 m position and 0.25 m/s velocity error per axis,
    /// 5 % dropout. The figures are of the order of a small-craft marine radar with target
    /// tracking in clutter (range resolution of metres, tracked speed to a few tenths of a
    /// m/s) and of AIS-less contacts lost now and then. Tracked with the default
    /// [`TrackConfig`].
    pub fn rough() -> Self {
        Self {
            range: Some(1500.0),
            position_sigma: 5.0,
            velocity_sigma: 0.25,
            dropout: 0.05,
            tracking: Some(TrackConfig::default()),
        }
    }

    /// Whether the sensor draws random numbers at all.
    pub fn is_noisy(&self) -> bool {
        self.position_sigma > 0.0 || self.velocity_sigma > 0.0 || self.dropout > 0.0
    }

    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        if let Some(r) = self.range {
            positive_within(
                "sensor.range",
                r,
                MAX_RANGE,
                "must be finite, > 0 and at most 1e8 m",
            )?;
        }
        within(
            "sensor.position_sigma",
            self.position_sigma,
            0.0,
            MAX_POSITION_SIGMA,
            "must be finite, >= 0 and at most 1e4 m",
        )?;
        within(
            "sensor.velocity_sigma",
            self.velocity_sigma,
            0.0,
            MAX_SPEED,
            "must be finite, >= 0 and at most 100 m/s",
        )?;
        probability("sensor.dropout", self.dropout)?;
        match self.tracking {
            Some(t) => t.validate(),
            None => Ok(()),
        }
    }
}

/// True position and velocity over ground of a ship.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    /// Position (m).
    pub position: Vec2,
    /// Velocity over ground (m/s).
    pub velocity: Vec2,
}

/// One sensed ship.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Index of the ship in the truth slice.
    pub index: usize,
    /// Sensed position (m).
    pub position: Vec2,
    /// Sensed velocity over ground (m/s).
    pub velocity: Vec2,
}

/// A seeded sensor.
#[derive(Debug, Clone)]
pub struct Sensor {
    config: SensorConfig,
    rng: Xoshiro256PlusPlus,
}

impl Sensor {
    /// A sensor whose noise is fixed by `seed`.
    pub fn new(config: SensorConfig, seed: u64) -> Result<Self> {
        config.validate()?;
        Ok(Self {
            config,
            rng: Xoshiro256PlusPlus::seed_from_u64(seed),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SensorConfig {
        &self.config
    }

    /// Senses `ships` from `own_position`, replacing the contents of `out`, in the order of
    /// `ships`. Allocation-free once `out` has capacity for every ship.
    ///
    /// A noisy sensor draws the same five numbers per ship every step (dropout, then position
    /// and velocity noise), detected or not, so one ship's fate never shifts another's noise.
    pub fn observe(&mut self, own_position: Vec2, ships: &[Kinematics], out: &mut Vec<Contact>) {
        self.observe_each(own_position, ships.iter().copied(), out);
    }

    /// [`Sensor::observe`] over the ships as they come (no buffer of their kinematics).
    pub fn observe_each(
        &mut self,
        own_position: Vec2,
        ships: impl IntoIterator<Item = Kinematics>,
        out: &mut Vec<Contact>,
    ) {
        self.observe_present(own_position, ships.into_iter().map(Some), out);
    }

    /// [`Sensor::observe_each`] where `None` is a ship that is not there (an agent that has
    /// left a multi-agent world): never sensed, no noise drawn for it, its index kept.
    pub fn observe_present(
        &mut self,
        own_position: Vec2,
        ships: impl IntoIterator<Item = Option<Kinematics>>,
        out: &mut Vec<Contact>,
    ) {
        out.clear();
        let c = self.config;
        let range_sq = c.range.map_or(f64::INFINITY, |r| r * r);
        let noisy = c.is_noisy();
        for (index, ship) in ships.into_iter().enumerate() {
            let Some(ship) = ship else { continue };
            let mut contact = Contact {
                index,
                position: ship.position,
                velocity: ship.velocity,
            };
            let mut missed = false;
            if noisy {
                missed = self.rng.random::<f64>() < c.dropout;
                let n: [f64; 4] = std::array::from_fn(|_| self.rng.sample(StandardNormal));
                contact.position += Vec2::new(n[0], n[1]) * c.position_sigma;
                contact.velocity += Vec2::new(n[2], n[3]) * c.velocity_sigma;
            }
            let in_range = (ship.position - own_position).norm_squared() <= range_sq;
            if in_range && !missed {
                out.push(contact);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ship(x: f64, y: f64) -> Kinematics {
        Kinematics {
            position: Vec2::new(x, y),
            velocity: Vec2::new(1.0, -2.0),
        }
    }

    #[test]
    fn default_is_the_truth() {
        let mut s = Sensor::new(SensorConfig::default(), 0).unwrap();
        let ships = [ship(1e6, 0.0), ship(-3.0, 4.0)];
        let mut out = Vec::new();
        s.observe(Vec2::zeros(), &ships, &mut out);
        assert_eq!(out.len(), 2);
        for (c, t) in out.iter().zip(&ships) {
            assert_eq!((c.position, c.velocity), (t.position, t.velocity));
        }
    }

    #[test]
    fn noise_has_the_configured_statistics() {
        let config = SensorConfig {
            position_sigma: 5.0,
            velocity_sigma: 0.3,
            ..Default::default()
        };
        let mut s = Sensor::new(config, 11).unwrap();
        let ships = [ship(100.0, 50.0)];
        let mut out = Vec::with_capacity(1);
        let n = 100_000;
        let mut sums = [0.0; 4];
        let mut sq = [0.0; 4];
        for _ in 0..n {
            s.observe(Vec2::zeros(), &ships, &mut out);
            let e = [
                out[0].position.x - 100.0,
                out[0].position.y - 50.0,
                out[0].velocity.x - 1.0,
                out[0].velocity.y + 2.0,
            ];
            for k in 0..4 {
                sums[k] += e[k];
                sq[k] += e[k] * e[k];
            }
        }
        for (k, sigma) in [5.0, 5.0, 0.3, 0.3].into_iter().enumerate() {
            let mean = sums[k] / n as f64;
            let std = (sq[k] / n as f64 - mean * mean).sqrt();
            // Five standard errors on the mean; 2 % on the standard deviation.
            assert!(
                mean.abs() < 5.0 * sigma / (n as f64).sqrt(),
                "axis {k} mean {mean}"
            );
            assert!((std - sigma).abs() < 0.02 * sigma, "axis {k} std {std}");
        }
    }

    #[test]
    fn range_cuts_off_on_the_true_range() {
        let config = SensorConfig {
            range: Some(1000.0),
            position_sigma: 50.0,
            ..Default::default()
        };
        let mut s = Sensor::new(config, 1).unwrap();
        let own = Vec2::new(10.0, 10.0);
        let ships = [ship(10.0, 1009.99), ship(1010.0, 10.0), ship(10.0, -990.01)];
        let mut out = Vec::new();
        for _ in 0..100 {
            s.observe(own, &ships, &mut out);
            let idx: Vec<usize> = out.iter().map(|c| c.index).collect();
            assert_eq!(idx, [0, 1], "exactly at the range counts as detected");
        }
    }

    #[test]
    fn dropout_rate_matches() {
        let config = SensorConfig {
            dropout: 0.2,
            ..Default::default()
        };
        let mut s = Sensor::new(config, 5).unwrap();
        let ships = [ship(1.0, 1.0), ship(2.0, 2.0)];
        let mut out = Vec::new();
        let (n, mut seen) = (50_000, 0usize);
        for _ in 0..n {
            s.observe(Vec2::zeros(), &ships, &mut out);
            seen += out.len();
        }
        let rate = 1.0 - seen as f64 / (2 * n) as f64;
        assert!((rate - 0.2).abs() < 0.01, "dropout {rate}");
    }

    #[test]
    fn deterministic_aligned_and_allocation_free() {
        let ships = [ship(10.0, 0.0), ship(400.0, 0.0), ship(-20.0, 5.0)];
        let run = |seed: u64, ships: &[Kinematics]| {
            let mut s = Sensor::new(SensorConfig::rough(), seed).unwrap();
            let mut out = Vec::with_capacity(ships.len());
            let ptr = out.as_ptr();
            let mut bits = Vec::new();
            for _ in 0..50 {
                s.observe(Vec2::zeros(), ships, &mut out);
                assert_eq!(out.as_ptr(), ptr, "no reallocation");
                for c in &out {
                    bits.push((c.index, c.position.x.to_bits(), c.velocity.y.to_bits()));
                }
            }
            bits
        };
        assert_eq!(run(3, &ships), run(3, &ships));
        assert_ne!(run(3, &ships), run(4, &ships));
        // Moving ship 1 out of range changes nothing for the others.
        let mut far = ships;
        far[1].position.x = 1e5;
        let keep =
            |v: Vec<(usize, u64, u64)>| v.into_iter().filter(|c| c.0 != 1).collect::<Vec<_>>();
        assert_eq!(keep(run(3, &ships)), keep(run(3, &far)));
    }

    #[test]
    fn config_serde_and_validation() {
        let r = SensorConfig::rough();
        r.validate().unwrap();
        let s = serde_json::to_string(&r).unwrap();
        assert_eq!(serde_json::from_str::<SensorConfig>(&s).unwrap(), r);
        assert_eq!(
            serde_json::from_str::<SensorConfig>("{}").unwrap(),
            SensorConfig::default()
        );
        assert!(serde_json::from_str::<SensorConfig>(r#"{"latency": 1}"#).is_err());
        let bad = SensorConfig {
            dropout: 1.5,
            ..Default::default()
        };
        assert!(matches!(
            Sensor::new(bad, 0),
            Err(crate::SimError::Invalid {
                field: "sensor.dropout",
                ..
            })
        ));
    }
}
