//! A run's `checkpoint.safetensors` under seeded byte mutations (`physics_envs::mutation`):
//! every mutated file is refused with an error naming it or loads to the same contents, never
//! a panic; a correct load of a changed file is impossible, as the sha256 covers every byte
//! that carries meaning.

use model::{
    AdamW, Checkpoint, DecisionTransformer, ModelConfig, PromptKind, StateStats, TrainConfig,
};
use physics_envs::mutation::Mutator;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

#[test]
fn checkpoint_mutations_are_refused_by_name_never_a_panic() {
    let config = ModelConfig::new(4, 2, 2)
        .hidden(16)
        .layers(1)
        .context(5)
        .prompt(PromptKind::TaskLearnedDt { tokens: 2 });
    let model =
        DecisionTransformer::new(config.clone(), &mut ChaCha8Rng::seed_from_u64(3)).unwrap();
    let optimizer = AdamW::new(model.params.len());
    let checkpoint = Checkpoint {
        model,
        optimizer,
        stats: StateStats {
            mean: vec![0.5; 4],
            std: vec![2.0; 4],
        },
        train_config: TrainConfig::new(config),
        iteration: 7,
        step: 70,
    };
    let root = tempfile::tempdir().unwrap();
    let good = root.path().join("good.safetensors");
    checkpoint.save(&good).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let path = root.path().join("checkpoint.safetensors");
    let mut refused = 0;
    Mutator::new(bytes.clone(), 0xc4ec).each_case("checkpoint", 3000, |case, mutated| {
        std::fs::write(&path, mutated).unwrap();
        match Checkpoint::load(&path) {
            Err(e) => {
                assert!(
                    e.to_string().contains("checkpoint.safetensors"),
                    "case {case}: {e}"
                );
                refused += 1;
            }
            Ok(loaded) => {
                assert_eq!(loaded.model.params, checkpoint.model.params, "case {case}");
                assert_eq!((loaded.iteration, loaded.step), (7, 70), "case {case}");
            }
        }
    });
    assert!(refused > 2500, "{refused} of 3000 refused");
}
