//! A frozen copy of a learner's policy, to collect data with after training.
//!
//! D4RL's locomotion datasets are rollouts of fixed SAC checkpoints with the policy's own
//! stochastic actions (Fu et al. 2020, "D4RL", §5: "medium" is a policy trained to about a
//! third of the expert's return, both sampled). mpdt's paper-size locomotion data are made the
//! same way from snapshots taken while the learner trains, so an [`ActorSnapshot`] is the
//! actor's shape and parameters and nothing else: sampling it needs no critic, replay or
//! optimiser, and the caller owns the noise, as for [`Actor::sample`].

use super::actor::{Actor, ActorCache};
use super::learner::Sac;
use super::state::StateFile;
use crate::error::{ModelError, Result};

/// The actor of a [`Sac`] at one moment.
#[derive(Clone, Debug, PartialEq)]
pub struct ActorSnapshot {
    actor: Actor,
    hidden: Vec<usize>,
    params: Vec<f32>,
}

impl Sac {
    /// The current policy, frozen.
    pub fn actor_snapshot(&self) -> ActorSnapshot {
        ActorSnapshot {
            actor: self.actor.clone(),
            hidden: self.cfg.hidden.clone(),
            params: self.actor_params.clone(),
        }
    }
}

impl ActorSnapshot {
    /// Input length (observation plus any conditioning).
    pub fn obs_dim(&self) -> usize {
        self.actor.net().inp()
    }

    /// Action length.
    pub fn act_dim(&self) -> usize {
        self.actor.act_dim()
    }

    /// The parameters (for checksums in provenance).
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// A sample of π(·|obs) for one observation with noise `eps` (`act_dim` draws of N(0, 1)):
    /// the action the learner would have explored with.
    pub fn sample<'c>(
        &self,
        cache: &'c mut ActorCache<f32>,
        obs: &[f32],
        eps: &[f32],
    ) -> &'c [f32] {
        self.actor.sample(&self.params, cache, obs, eps);
        cache.action()
    }

    /// Writes the snapshot into `file` under `actor.` keys.
    pub fn save(&self, file: &mut StateFile) {
        file.put_value("actor.obs_dim", self.obs_dim());
        file.put_value("actor.act_dim", self.act_dim());
        let hidden = serde_json::to_string(&self.hidden).expect("widths serialise");
        file.put_value("actor.hidden", hidden);
        file.put_tensor("actor.params", &self.params);
    }

    /// The snapshot [`Self::save`] wrote into `file`.
    pub fn load(file: &StateFile) -> Result<Self> {
        let text: String = file.value("actor.hidden")?;
        let hidden: Vec<usize> =
            serde_json::from_str(&text).map_err(|e| ModelError::Checkpoint {
                path: file.path.clone(),
                reason: format!("metadata `actor.hidden` = {text:?}: {e}"),
            })?;
        let actor = Actor::new(
            file.value("actor.obs_dim")?,
            &hidden,
            file.value("actor.act_dim")?,
        );
        let params = file
            .tensor("actor.params", Some(actor.net().param_len()))?
            .to_vec();
        Ok(Self {
            actor,
            hidden,
            params,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sac::SacConfig;

    #[test]
    fn a_snapshot_samples_as_the_learner_and_round_trips_through_a_file() {
        let mut sac = Sac::new(
            SacConfig::default().hidden(vec![8, 8]).learning_starts(0),
            3,
            2,
        );
        let snap = sac.actor_snapshot();
        let file = {
            let mut f = StateFile::new("snap.safetensors");
            snap.save(&mut f);
            StateFile::from_bytes(&f.to_bytes().unwrap(), "snap.safetensors").unwrap()
        };
        let back = ActorSnapshot::load(&file).unwrap();
        assert_eq!(back, snap);
        let (obs, eps) = ([0.1, -0.4, 0.7], [0.3, -1.2]);
        let mut cache = ActorCache::default();
        let a = back.sample(&mut cache, &obs, &eps).to_vec();
        let mut direct = ActorCache::default();
        sac.actor.sample(&sac.actor_params, &mut direct, &obs, &eps);
        assert_eq!(a, direct.action());
        assert!(a.iter().all(|x| x.abs() < 1.0));
        // the learner's exploration draws the same kind of action from its own noise
        assert_eq!(sac.act(&obs).len(), 2);
        let mut wrong = file.clone();
        wrong.put_tensor("actor.params", &[0.0; 3]);
        let err = ActorSnapshot::load(&wrong).unwrap_err().to_string();
        assert!(
            err.contains("actor.params") && err.contains("snap.safetensors"),
            "{err}"
        );
    }
}
