//! Safety distance (eq. 4), collision distance (eq. 5) and the adaptive safety radius (eqs. 6-7).
//!
//! The paper leaves `f_d`, `f_t`, `k_df` and `k_tf` open and writes eq. 6 as
//! `r_OR_safe = k_df [f_d(gamma_d) + f_t(gamma_t)] d_safe`. Read literally, the radius would fall
//! to zero for distant, slow traffic, which would let the discs touch. searoom therefore reads
//! eq. 6 as an interpolation between the bare combined radius and the safety distance:
//!
//! `r_safe = r_OR + (d_safe - r_OR) * (f_d(gamma_d) + f_t(gamma_t)) / 2`,
//! `gamma_d = k_df * max(d_c, 0) / d_safe`, `gamma_t = k_tf * t_c / T` (eq. 7),
//! `f_d(g) = f_t(g) = exp(-g)`.
//!
//! Why these: `exp(-g)` is smooth, bounded in `(0, 1]`, strictly decreasing, equal to 1 at contact
//! and to 0 in the limit, so the radius grows smoothly from `r_OR` (far and slow: `d_c, t_c -> inf`)
//! to the bound `d_safe` (close and fast: `d_c, t_c -> 0`), never leaves `[r_OR, d_safe]`, and
//! never jumps as a ship moves (a jump would make the shield chatter). The factor 1/2 plays the
//! role of the paper's leading `k_df`, normalising the sum of the two terms.

use crate::error::{GeometryError, Result, horizon as check_horizon, non_negative};

/// Safety distance, eq. 4: `d_safe = r_OR + v_OR T + a_Omax T^2 / 2`.
///
/// `r_or` combined radius (m), `v_or` relative speed (m/s), `t` action period (s), `a_o_max` the
/// obstacle's largest acceleration (m/s^2). All must be finite and non-negative.
pub fn d_safe(r_or: f64, v_or: f64, t: f64, a_o_max: f64) -> Result<f64> {
    let (r, v, t, a) = (
        non_negative("r_or", r_or)?,
        non_negative("v_or", v_or)?,
        non_negative("t", t)?,
        non_negative("a_o_max", a_o_max)?,
    );
    Ok(d_safe_unchecked(r, v, t, a))
}

/// [`d_safe`] without validation, for inputs checked where they were set (a simulation's
/// validated state and configuration): the same value for valid inputs, garbage for others.
#[inline]
pub fn d_safe_unchecked(r_or: f64, v_or: f64, t: f64, a_o_max: f64) -> f64 {
    r_or + v_or * t + 0.5 * a_o_max * t * t
}

/// Collision distance, eq. 5: `d_c = d_RO - r_OR` (negative when the discs overlap).
pub fn collision_distance(d_ro: f64, r_or: f64) -> Result<f64> {
    Ok(non_negative("d_ro", d_ro)? - non_negative("r_or", r_or)?)
}

/// The open factors of eqs. 6-7 with searoom's defaults (`k_df = k_tf = 1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveRadius {
    /// Distance factor `k_df` of eq. 7 (> 0): larger values shrink the radius sooner with distance.
    pub k_df: f64,
    /// Time factor `k_tf` of eq. 7 (> 0): larger values shrink the radius sooner with time.
    pub k_tf: f64,
}

impl Default for AdaptiveRadius {
    fn default() -> Self {
        Self {
            k_df: 1.0,
            k_tf: 1.0,
        }
    }
}

/// `f_d = f_t`: smooth, bounded in `(0, 1]`, strictly decreasing, `f(0) = 1`, `f(inf) = 0`.
#[inline]
pub fn decay(gamma: f64) -> f64 {
    (-gamma).exp()
}

impl AdaptiveRadius {
    /// Validated factors.
    pub fn new(k_df: f64, k_tf: f64) -> Result<Self> {
        for (name, k) in [("k_df", k_df), ("k_tf", k_tf)] {
            if !(k.is_finite() && k > 0.0) {
                return Err(GeometryError::InvalidRange {
                    name,
                    reason: "must be finite and > 0",
                });
            }
        }
        Ok(Self { k_df, k_tf })
    }

    /// Adaptive safety radius (eqs. 6-7), in `[r_or, max(r_or, d_safe)]`.
    ///
    /// `r_or` combined radius, `d_safe` from eq. 4, `d_c` from eq. 5 (clamped at 0 when the
    /// discs overlap), `t_c` time to collision (`inf` allowed: no collision course), `t` the action
    /// period of eq. 4 (> 0).
    pub fn radius(&self, r_or: f64, d_safe: f64, d_c: f64, t_c: f64, t: f64) -> Result<f64> {
        let r_or = non_negative("r_or", r_or)?;
        let d_safe = non_negative("d_safe", d_safe)?;
        if d_c.is_nan() {
            return Err(GeometryError::NonFinite { name: "d_c" });
        }
        let t_c = check_horizon("t_c", t_c)?;
        let t = non_negative("t", t)?;
        if t == 0.0 {
            return Err(GeometryError::InvalidRange {
                name: "t",
                reason: "must be > 0",
            });
        }
        if d_safe <= r_or {
            return Ok(r_or);
        }
        let gamma_d = self.k_df * d_c.max(0.0) / d_safe;
        let gamma_t = self.k_tf * t_c / t;
        Ok(r_or + (d_safe - r_or) * 0.5 * (decay(gamma_d) + decay(gamma_t)))
    }
}
