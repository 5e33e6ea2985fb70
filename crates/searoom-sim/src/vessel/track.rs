//! Contact tracking: one track per sensed ship, a constant-velocity Kalman filter fed by the
//! sensor's detections ([`crate::vessel::sensor`]), coasting through dropouts and deleted
//! after [`TrackConfig::coast_time`] without a detection. The observation and the shield read
//! the tracks, so a contact missed for a step is still there, predicted, with its grown
//! uncertainty.
//!
//! Model (per axis, east and north alike and independent): state `(p, v)`, motion
//! `p' = p + v dt`, white-noise acceleration of spectral density `q`
//! ([`TrackConfig::process_noise`]), so the process noise of one interval is
//! `q [[dt^3/3, dt^2/2], [dt^2/2, dt]]`; the sensor measures `p` and `v` with the standard
//! deviations of its [`SensorConfig`] (`R = diag(sigma_p^2, sigma_v^2)`). Both axes see the
//! same noise and the same detections, so one 2x2 covariance ([`TrackCovariance`]) serves
//! both: the position error is isotropic. A track starts at its first detection with
//! `P = R`. An exact sensor (both deviations zero) is the filter's limit: the track takes the
//! detection as it is, with zero covariance.
//!
//! Association is by the sensor's ship index (as AIS identities or a radar tracker's
//! numbers would give it): tracking here is about the noise and the dropouts, not about
//! which echo is which.
//!
//! Owns the filter and its per-ship slots (sized once: nothing allocates per step); uses the
//! sensor's types and the shared files.

use serde::{Deserialize, Serialize};

use crate::Vec2;
use crate::bounds::MAX_DURATION;
use crate::error::{Result, within};
use crate::vessel::sensor::{Contact, SensorConfig};

/// Largest process noise accepted (m^2/s^3): a random acceleration of 100 m/s^2 per second.
const MAX_PROCESS_NOISE: f64 = 1e4;

/// Tracking settings; `{}` is the default tracker.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrackConfig {
    /// Spectral density `q` of the white-noise acceleration (m^2/s^3, at most 1e4). Default
    /// 0.05: a track's velocity follows a turn within a step or two (a small craft turning at
    /// 20 degrees/s changes its velocity by about 1 m/s^2) while it still halves the rough
    /// sensor's position noise.
    pub process_noise: f64,
    /// How long a track coasts on its prediction without a detection; one that has coasted
    /// longer is deleted (s, at most 1e6). Default 5: at a 1 s interval that takes six misses
    /// in a row, about once in 64 million contact-steps at the rough sensor's 5 % dropout,
    /// while a ship that leaves the range is gone soon enough.
    pub coast_time: f64,
}

impl Default for TrackConfig {
    fn default() -> Self {
        Self {
            process_noise: 0.05,
            coast_time: 5.0,
        }
    }
}

impl TrackConfig {
    /// Checks every field; the error names the first bad one.
    pub fn validate(&self) -> Result<()> {
        within(
            "sensor.tracking.process_noise",
            self.process_noise,
            0.0,
            MAX_PROCESS_NOISE,
            "must be finite, >= 0 and at most 1e4 m^2/s^3",
        )?;
        within(
            "sensor.tracking.coast_time",
            self.coast_time,
            0.0,
            MAX_DURATION,
            "must be finite, >= 0 and at most 1e6 s",
        )
    }
}

/// A track's covariance per axis (the same for east and north): position variance (m^2),
/// position-velocity covariance (m^2/s) and velocity variance (m^2/s^2).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackCovariance {
    /// Variance of the position error per axis (m^2).
    pub position: f64,
    /// Covariance of the position and velocity errors per axis (m^2/s).
    pub cross: f64,
    /// Variance of the velocity error per axis (m^2/s^2).
    pub velocity: f64,
}

impl TrackCovariance {
    /// No uncertainty: an exact sensor's contact.
    pub const EXACT: Self = Self {
        position: 0.0,
        cross: 0.0,
        velocity: 0.0,
    };

    /// Standard deviation per axis of the position error `t` seconds ahead when the contact
    /// keeps its velocity (m): `sqrt(P_pp + 2 t P_pv + t^2 P_vv)`.
    pub fn position_sigma_at(&self, t: f64) -> f64 {
        (self.position + 2.0 * t * self.cross + t * t * self.velocity)
            .max(0.0)
            .sqrt()
    }

    /// Whether there is no uncertainty at all.
    pub fn is_exact(&self) -> bool {
        self.position == 0.0 && self.cross == 0.0 && self.velocity == 0.0
    }

    /// The covariance `dt` seconds later, with process noise `q` (the prediction step).
    pub fn predicted(&self, dt: f64, q: f64) -> Self {
        let (pp, pv, vv) = (self.position, self.cross, self.velocity);
        Self {
            position: pp + 2.0 * dt * pv + dt * dt * vv + q * dt * dt * dt / 3.0,
            cross: pv + dt * vv + q * dt * dt / 2.0,
            velocity: vv + q * dt,
        }
    }
}

/// One ship's track.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactTrack {
    /// Estimated position (m).
    pub position: Vec2,
    /// Estimated velocity over ground (m/s).
    pub velocity: Vec2,
    /// Its covariance per axis.
    pub covariance: TrackCovariance,
    /// Time since the last detection (s; 0 when detected this step).
    pub coasting: f64,
}

/// The tracks of every ship own ship may sense, one slot per ship.
#[derive(Debug, Clone)]
pub struct Tracker {
    config: TrackConfig,
    /// Measurement variances per axis (position, velocity).
    r: (f64, f64),
    slots: Vec<Option<ContactTrack>>,
    contacts: Vec<Contact>,
    covariances: Vec<TrackCovariance>,
}

impl Tracker {
    /// A tracker for `ships` ships seen by a sensor with `sensor`'s noise.
    pub fn new(config: TrackConfig, sensor: &SensorConfig, ships: usize) -> Result<Self> {
        config.validate()?;
        sensor.validate()?;
        Ok(Self {
            config,
            r: (
                sensor.position_sigma * sensor.position_sigma,
                sensor.velocity_sigma * sensor.velocity_sigma,
            ),
            slots: vec![None; ships],
            contacts: Vec::with_capacity(ships),
            covariances: Vec::with_capacity(ships),
        })
    }

    /// The configuration.
    pub fn config(&self) -> &TrackConfig {
        &self.config
    }

    /// Advances every track by `dt` seconds and takes in this step's `detections` (in ship
    /// order, as [`crate::vessel::sensor::Sensor::observe`] gives them; a detection of a ship
    /// beyond the slots is ignored). Allocation-free.
    pub fn update(&mut self, dt: f64, detections: &[Contact]) {
        let q = self.config.process_noise;
        for slot in self.slots.iter_mut().flatten() {
            if dt > 0.0 {
                slot.position += slot.velocity * dt;
                slot.covariance = slot.covariance.predicted(dt, q);
            }
            slot.coasting += dt;
        }
        for d in detections {
            let Some(slot) = self.slots.get_mut(d.index) else {
                continue;
            };
            *slot = Some(match *slot {
                Some(t) => corrected(self.r, t, d),
                None => initiated(self.r, d),
            });
        }
        let coast = self.config.coast_time;
        self.contacts.clear();
        self.covariances.clear();
        for (index, slot) in self.slots.iter_mut().enumerate() {
            if slot.is_some_and(|t| t.coasting > coast) {
                *slot = None;
            }
            if let Some(t) = slot {
                self.contacts.push(Contact {
                    index,
                    position: t.position,
                    velocity: t.velocity,
                });
                self.covariances.push(t.covariance);
            }
        }
    }

    /// The present tracks as contacts, in ship order (`Contact::index` is the ship's).
    pub fn contacts(&self) -> &[Contact] {
        &self.contacts
    }

    /// The covariance of each of [`Tracker::contacts`], in the same order.
    pub fn covariances(&self) -> &[TrackCovariance] {
        &self.covariances
    }

    /// The track of ship `index`, if it has one.
    pub fn track(&self, index: usize) -> Option<&ContactTrack> {
        self.slots.get(index).and_then(Option::as_ref)
    }

    /// Forgets every track.
    pub fn clear(&mut self) {
        self.slots.iter_mut().for_each(|s| *s = None);
        self.contacts.clear();
        self.covariances.clear();
    }
}

fn initiated(r: (f64, f64), d: &Contact) -> ContactTrack {
    ContactTrack {
        position: d.position,
        velocity: d.velocity,
        covariance: TrackCovariance {
            position: r.0,
            cross: 0.0,
            velocity: r.1,
        },
        coasting: 0.0,
    }
}

/// The Kalman update with `H = I`: `K = P (P + R)^-1`, `x += K (z - x)`, `P = (I - K) P`.
fn corrected(r: (f64, f64), t: ContactTrack, d: &Contact) -> ContactTrack {
    let (rp, rv) = r;
    if rp == 0.0 && rv == 0.0 {
        // An exact measurement is the state.
        return ContactTrack {
            coasting: 0.0,
            ..initiated(r, d)
        };
    }
    let TrackCovariance {
        position: pp,
        cross: pv,
        velocity: vv,
    } = t.covariance;
    let (s11, s12, s22) = (pp + rp, pv, vv + rv);
    let det = s11 * s22 - s12 * s12;
    if det.is_nan() || det <= 0.0 {
        // A singular innovation (one exact axis of measurement and no prior spread):
        // nothing to weigh, take the detection.
        return ContactTrack {
            coasting: 0.0,
            ..initiated(r, d)
        };
    }
    let (i11, i12, i22) = (s22 / det, -s12 / det, s11 / det);
    // K = P S^-1 (2x2, P and S symmetric).
    let k11 = pp * i11 + pv * i12;
    let k12 = pp * i12 + pv * i22;
    let k21 = pv * i11 + vv * i12;
    let k22 = pv * i12 + vv * i22;
    let (ep, ev) = (d.position - t.position, d.velocity - t.velocity);
    // (I - K) P, symmetrised against rounding.
    let npp = (1.0 - k11) * pp - k12 * pv;
    let npv = 0.5 * (((1.0 - k11) * pv - k12 * vv) + (-k21 * pp + (1.0 - k22) * pv));
    let nvv = -k21 * pv + (1.0 - k22) * vv;
    ContactTrack {
        position: t.position + ep * k11 + ev * k12,
        velocity: t.velocity + ep * k21 + ev * k22,
        covariance: TrackCovariance {
            position: npp.max(0.0),
            cross: npv,
            velocity: nvv.max(0.0),
        },
        coasting: 0.0,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::vessel::sensor::{Kinematics, Sensor};

    fn detection(index: usize, p: Vec2, v: Vec2) -> Contact {
        Contact {
            index,
            position: p,
            velocity: v,
        }
    }

    fn tracker(ships: usize) -> Tracker {
        Tracker::new(TrackConfig::default(), &SensorConfig::rough(), ships).unwrap()
    }

    #[test]
    fn prediction_matches_the_closed_form() {
        let c = TrackCovariance {
            position: 4.0,
            cross: 0.5,
            velocity: 0.25,
        };
        let p = c.predicted(2.0, 0.3);
        // F P F' + Q with F = [[1, 2], [0, 1]].
        assert!((p.position - (4.0 + 2.0 + 1.0 + 0.3 * 8.0 / 3.0)).abs() < 1e-12);
        assert!((p.cross - (0.5 + 0.5 + 0.3 * 2.0)).abs() < 1e-12);
        assert!((p.velocity - (0.25 + 0.6)).abs() < 1e-12);
        // Kept velocity: the spread ahead is the predicted spread without process noise.
        let ahead = c.position_sigma_at(2.0);
        assert!((ahead * ahead - c.predicted(2.0, 0.0).position).abs() < 1e-12);
    }

    #[test]
    fn a_first_update_weighs_by_the_inverse_variances() {
        // Two equal measurements of a still ship: the second halves the variances and
        // averages the positions (no motion, no process noise).
        let config = TrackConfig {
            process_noise: 0.0,
            ..TrackConfig::default()
        };
        let mut t = Tracker::new(config, &SensorConfig::rough(), 1).unwrap();
        t.update(0.0, &[detection(0, Vec2::new(10.0, 0.0), Vec2::zeros())]);
        t.update(0.0, &[detection(0, Vec2::new(20.0, 4.0), Vec2::zeros())]);
        let track = t.track(0).unwrap();
        assert!((track.position - Vec2::new(15.0, 2.0)).norm() < 1e-12);
        assert!((track.covariance.position - 12.5).abs() < 1e-12);
        assert!((track.covariance.velocity - 0.0625 / 2.0).abs() < 1e-12);
    }

    #[test]
    fn a_still_contact_converges_on_its_position() {
        let truth = [Kinematics {
            position: Vec2::new(300.0, -200.0),
            velocity: Vec2::zeros(),
        }];
        let mut sensor = Sensor::new(
            SensorConfig {
                dropout: 0.0,
                ..SensorConfig::rough()
            },
            9,
        )
        .unwrap();
        let mut t = tracker(1);
        let mut seen = Vec::with_capacity(1);
        let mut variance = f64::INFINITY;
        for k in 0..400 {
            sensor.observe(Vec2::zeros(), &truth, &mut seen);
            t.update(if k == 0 { 0.0 } else { 1.0 }, &seen);
            let now = t.covariances()[0].position;
            if k > 0 {
                assert!(now <= variance + 1e-12, "the variance settles from above");
            }
            variance = now;
        }
        // Steady state well below the sensor's 25 m^2; the error within four deviations.
        assert!(variance < 25.0 / 2.0, "{variance}");
        let err = (t.contacts()[0].position - truth[0].position).norm();
        assert!(
            err < 4.0 * variance.sqrt() * std::f64::consts::SQRT_2,
            "{err}"
        );
    }

    #[test]
    fn a_dropped_contact_coasts_with_growing_covariance_then_is_deleted() {
        let mut t = tracker(2);
        let v = Vec2::new(2.0, -1.0);
        let both = [
            detection(0, Vec2::zeros(), v),
            detection(1, Vec2::new(50.0, 0.0), Vec2::zeros()),
        ];
        t.update(0.0, &both);
        t.update(1.0, &both);
        let start = *t.track(0).unwrap();
        let mut last = start.covariance.position;
        // Ship 0 is missed from now on; ship 1 stays seen.
        for k in 1..=5 {
            t.update(1.0, &both[1..]);
            let track = t.track(0).expect("coasting within the coast time");
            assert_eq!(track.coasting, k as f64);
            assert!((track.position - (start.position + start.velocity * k as f64)).norm() < 1e-9);
            assert!(track.covariance.position > last, "grows while coasting");
            last = track.covariance.position;
            assert_eq!(t.contacts().len(), 2);
            assert_eq!(t.contacts()[0].index, 0);
        }
        t.update(1.0, &both[1..]);
        assert!(t.track(0).is_none(), "deleted past the coast time");
        assert_eq!(t.contacts().len(), 1);
        assert_eq!((t.contacts()[0].index, t.covariances().len()), (1, 1));
        // Seen again: a new track from the detection.
        t.update(1.0, &both);
        assert_eq!(t.track(0).unwrap().position, Vec2::zeros());
    }

    #[test]
    fn an_exact_sensor_gives_the_detections_bit_for_bit() {
        let mut t = Tracker::new(TrackConfig::default(), &SensorConfig::default(), 3).unwrap();
        let d = [
            detection(0, Vec2::new(0.1, 0.2), Vec2::new(0.3, 0.7)),
            detection(2, Vec2::new(-5.5, 1e3), Vec2::new(1.0 / 3.0, 0.0)),
        ];
        for _ in 0..3 {
            t.update(1.0, &d);
            assert_eq!(t.contacts(), &d);
            assert!(t.covariances().iter().all(TrackCovariance::is_exact));
        }
    }

    #[test]
    fn deterministic_and_allocation_free() {
        let truth = [
            Kinematics {
                position: Vec2::new(100.0, 0.0),
                velocity: Vec2::new(-2.0, 0.5),
            },
            Kinematics {
                position: Vec2::new(-40.0, 80.0),
                velocity: Vec2::new(0.0, -3.0),
            },
        ];
        let run = |seed: u64| {
            let mut sensor = Sensor::new(SensorConfig::rough(), seed).unwrap();
            let mut t = tracker(2);
            let mut seen = Vec::with_capacity(2);
            let ptrs = (t.contacts.as_ptr(), t.covariances.as_ptr());
            let mut bits = Vec::new();
            for _ in 0..200 {
                sensor.observe(Vec2::zeros(), &truth, &mut seen);
                t.update(1.0, &seen);
                assert_eq!((t.contacts.as_ptr(), t.covariances.as_ptr()), ptrs);
                for (c, p) in t.contacts().iter().zip(t.covariances()) {
                    bits.push((c.index, c.position.x.to_bits(), p.position.to_bits()));
                }
            }
            bits
        };
        assert_eq!(run(5), run(5));
        assert_ne!(run(5), run(6));
    }

    #[test]
    fn bad_settings_name_the_field() {
        let bad = TrackConfig {
            coast_time: -1.0,
            ..TrackConfig::default()
        };
        assert!(matches!(
            Tracker::new(bad, &SensorConfig::rough(), 1),
            Err(crate::SimError::Invalid {
                field: "sensor.tracking.coast_time",
                ..
            })
        ));
        let bad = TrackConfig {
            process_noise: f64::NAN,
            ..TrackConfig::default()
        };
        assert!(bad.validate().is_err());
        let parsed: TrackConfig = serde_json::from_str("{}").unwrap();
        assert_eq!(parsed, TrackConfig::default());
        assert!(serde_json::from_str::<TrackConfig>(r#"{"gate": 3}"#).is_err());
    }
}
