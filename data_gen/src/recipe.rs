//! The data registry: per problem, the scripted expert its expert data come from and the
//! criterion its expert data are checked against (`mpdt data summary`). One entry per problem
//! that has either; a problem defined in another crate adds its own with [`register_recipe`].
//! Whether a problem's data come from a scripted expert or from SAC learners is its task
//! file's `[paper] data`.

use physics_envs::Problem;
use physics_envs::registry::{Entry, Registry};
use physics_envs::tasks::maze_goal::Maze2d;
use physics_envs::tasks::ml10::MetaTask;

use crate::DataError;
use crate::experts::metaworld::{MetaWorldExpert, ScriptedTask};
use crate::experts::waypoint::WaypointExpert;
use crate::policy::PolicyFactory;
use crate::summary::BehaviourKind;

/// How one problem's data are made and checked.
#[derive(Clone, Copy)]
pub struct Recipe {
    /// The problem's registry id.
    pub problem: &'static str,
    /// The scripted expert of its expert data, if it has one.
    pub expert: Option<ScriptedExpert>,
    /// What its expert data must show, if anything beyond their returns.
    pub criterion: Option<BehaviourKind>,
}

/// A scripted expert.
#[derive(Clone, Copy)]
pub struct ScriptedExpert {
    /// Its name, the manifest's `generator`.
    pub name: &'static str,
    /// Whether it reports a task solved ([`crate::policy::Policy::solved`]).
    pub reports_solved: bool,
    /// Builds the factory of its per-episode policies for a problem.
    pub build: fn(&dyn Problem) -> Result<PolicyFactory, DataError>,
}

impl Entry for Recipe {
    fn id(&self) -> &'static str {
        self.problem
    }
}

/// Meta-World's scripted policy of one task family.
fn metaworld(task: ScriptedTask) -> Result<PolicyFactory, DataError> {
    Ok(Box::new(move |_| Ok(Box::new(MetaWorldExpert::new(task)))))
}

/// A Meta-World scripted policy, built by `build`.
const fn metaworld_expert(
    build: fn(&dyn Problem) -> Result<PolicyFactory, DataError>,
) -> Option<ScriptedExpert> {
    Some(ScriptedExpert {
        name: "metaworld-scripted-policy",
        reports_solved: false,
        build,
    })
}

/// The built-in problems' recipes.
const BUILTIN: [Recipe; 7] = [
    Recipe {
        problem: "cheetah-vel",
        expert: None,
        criterion: Some(BehaviourKind::TrackingError),
    },
    Recipe {
        problem: "ant-dir",
        expert: None,
        criterion: Some(BehaviourKind::DirectionalSpeed),
    },
    Recipe {
        problem: "ml1-reach",
        expert: metaworld_expert(|_| metaworld(ScriptedTask::Reach)),
        criterion: None,
    },
    Recipe {
        problem: "ml1-push",
        expert: metaworld_expert(|_| metaworld(ScriptedTask::Push)),
        criterion: None,
    },
    Recipe {
        problem: "ml1-pick-place",
        expert: metaworld_expert(|_| metaworld(ScriptedTask::PickPlace)),
        criterion: None,
    },
    Recipe {
        problem: "ml10",
        // each task's meta-task decides the policy
        expert: metaworld_expert(|_| {
            Ok(Box::new(|task| {
                let meta = MetaTask::of_task(task)
                    .ok_or_else(|| DataError::Invalid(format!("ml10 has no task {task}")))?;
                Ok(Box::new(MetaWorldExpert::new(ScriptedTask::for_meta_task(
                    meta,
                ))))
            }))
        }),
        criterion: None,
    },
    Recipe {
        problem: "maze2d",
        expert: Some(ScriptedExpert {
            name: "d4rl-waypoint-controller",
            reports_solved: true,
            build: |_| {
                let layout = Maze2d::load()?.layout().clone();
                Ok(Box::new(move |_| {
                    Ok(Box::new(WaypointExpert::new(layout.clone())))
                }))
            },
        }),
        criterion: None,
    },
];

static RECIPES: Registry<Recipe> = Registry::new(&BUILTIN);

/// The recipe of `problem`, if it has one.
pub fn recipe(problem: &str) -> Option<Recipe> {
    RECIPES.find(problem)
}

/// Adds a problem's recipe; a problem that already has one is refused.
pub fn register_recipe(recipe: Recipe) -> Result<(), DataError> {
    RECIPES
        .register(recipe)
        .map_err(|e| DataError::Invalid(format!("data registry: {e}")))
}

#[cfg(test)]
mod tests {
    use super::*;
    use physics_envs::{DataSource, PROBLEM_IDS, problem};

    /// Every built-in problem with scripted data has an expert, every SAC one a criterion.
    #[test]
    fn every_builtin_problem_has_the_recipe_its_data_source_needs() {
        for id in PROBLEM_IDS {
            let r = recipe(id).unwrap_or_else(|| panic!("{id} has no recipe"));
            match problem(id).unwrap().spec().paper.data {
                DataSource::Scripted => assert!(r.expert.is_some(), "{id}"),
                DataSource::Sac => assert!(r.expert.is_none() && r.criterion.is_some(), "{id}"),
            }
        }
        let err = register_recipe(BUILTIN[0]).err().unwrap().to_string();
        assert!(err.contains("'cheetah-vel' is already registered"), "{err}");
    }
}
