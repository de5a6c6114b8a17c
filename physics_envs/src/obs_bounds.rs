//! The box an observation lies in, as the source environment's observation space declares it:
//! what a Gymnasium `Box` of the problem carries, and what the contract test checks every
//! observation against.

use serde::{Deserialize, Serialize};

/// Per-coordinate bounds of a problem's observation, ±∞ where the source declares none.
///
/// Serialised with `null` for an infinite bound, since JSON has no infinity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(into = "Finite", from = "Finite")]
pub struct ObsBounds {
    /// Lower bound of each coordinate.
    pub low: Vec<f32>,
    /// Upper bound of each coordinate.
    pub high: Vec<f32>,
}

impl ObsBounds {
    /// No bound on any of `dim` coordinates (the MuJoCo locomotion and maze envs declare
    /// `Box(-inf, inf)`).
    pub fn unbounded(dim: usize) -> Self {
        Self {
            low: vec![f32::NEG_INFINITY; dim],
            high: vec![f32::INFINITY; dim],
        }
    }

    /// Number of coordinates.
    pub fn dim(&self) -> usize {
        self.low.len()
    }

    /// The first coordinate of `obs` outside its bounds, with its value, if any.
    pub fn first_outside(&self, obs: &[f32]) -> Option<(usize, f32)> {
        obs.iter()
            .zip(self.low.iter().zip(&self.high))
            .position(|(x, (lo, hi))| !(lo..=hi).contains(&x))
            .map(|i| (i, obs[i]))
    }
}

/// [`ObsBounds`] as written: `None` is −∞ in `low` and +∞ in `high`.
#[derive(Serialize, Deserialize)]
struct Finite {
    low: Vec<Option<f32>>,
    high: Vec<Option<f32>>,
}

impl From<ObsBounds> for Finite {
    fn from(b: ObsBounds) -> Self {
        let finite = |v: Vec<f32>| v.into_iter().map(|x| x.is_finite().then_some(x)).collect();
        Self {
            low: finite(b.low),
            high: finite(b.high),
        }
    }
}

impl From<Finite> for ObsBounds {
    fn from(f: Finite) -> Self {
        let or = |v: Vec<Option<f32>>, inf: f32| v.into_iter().map(|x| x.unwrap_or(inf)).collect();
        Self {
            low: or(f.low, f32::NEG_INFINITY),
            high: or(f.high, f32::INFINITY),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn infinite_bounds_survive_json_and_containment_is_per_coordinate() {
        let mut b = ObsBounds::unbounded(3);
        b.low[1] = -1.0;
        b.high[1] = 1.0;
        let json = serde_json::to_string(&b).unwrap();
        assert_eq!(json, r#"{"low":[null,-1.0,null],"high":[null,1.0,null]}"#);
        assert_eq!(serde_json::from_str::<ObsBounds>(&json).unwrap(), b);
        assert_eq!(b.first_outside(&[1e30, 0.5, -1e30]), None);
        assert_eq!(b.first_outside(&[0.0, 1.5, 0.0]), Some((1, 1.5)));
        assert_eq!(
            b.first_outside(&[0.0, f32::NAN, 0.0]).map(|(i, _)| i),
            Some(1)
        );
    }
}
