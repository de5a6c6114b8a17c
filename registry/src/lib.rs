//! A registry of entries by id: a built-in table plus entries registered at run time, so that a
//! crate outside this workspace can add a problem, its data recipe or a prompt layout and run
//! it through the same `gen`, `train` and `eval` functions, as `gymnasium.register` does for
//! environments. The one generic behind every registry of the workspace.

use std::sync::RwLock;

/// Something a [`Registry`] holds: it has an id.
pub trait Entry: Copy + Send + Sync + 'static {
    /// The id the registry finds it by.
    fn id(&self) -> &'static str;
}

/// Built-in entries plus those added by [`Registry::register`].
pub struct Registry<T: 'static> {
    builtin: &'static [T],
    added: RwLock<Vec<T>>,
}

impl<T: Entry> Registry<T> {
    /// A registry of `builtin` entries.
    pub const fn new(builtin: &'static [T]) -> Self {
        Self {
            builtin,
            added: RwLock::new(Vec::new()),
        }
    }

    /// Adds `entry`; an id that is already taken is refused, naming it.
    pub fn register(&self, entry: T) -> Result<(), String> {
        let mut added = self.added.write().unwrap_or_else(|e| e.into_inner());
        if self
            .builtin
            .iter()
            .chain(added.iter())
            .any(|e| e.id() == entry.id())
        {
            return Err(format!("'{}' is already registered", entry.id()));
        }
        added.push(entry);
        Ok(())
    }

    /// The entry with this id.
    pub fn find(&self, id: &str) -> Option<T> {
        let added = self.added.read().unwrap_or_else(|e| e.into_inner());
        self.builtin
            .iter()
            .chain(added.iter())
            .find(|e| e.id() == id)
            .copied()
    }

    /// Every id, built-in ones first, each part in registration order.
    pub fn ids(&self) -> Vec<&'static str> {
        let added = self.added.read().unwrap_or_else(|e| e.into_inner());
        self.builtin
            .iter()
            .chain(added.iter())
            .map(Entry::id)
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Clone, Copy)]
    struct E(&'static str, u8);

    impl Entry for E {
        fn id(&self) -> &'static str {
            self.0
        }
    }

    #[test]
    fn registered_entries_are_found_after_the_builtin_ones_and_ids_stay_unique() {
        static R: Registry<E> = Registry::new(&[E("a", 1), E("b", 2)]);
        R.register(E("c", 3)).unwrap();
        assert_eq!(R.ids(), ["a", "b", "c"]);
        assert_eq!(R.find("c").map(|e| e.1), Some(3));
        assert!(R.find("d").is_none());
        assert_eq!(
            R.register(E("a", 9)).unwrap_err(),
            "'a' is already registered"
        );
        assert_eq!(R.find("a").map(|e| e.1), Some(1));
    }
}
