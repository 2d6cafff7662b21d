//! Which model each stage slot draws: the library models the show asks for, fetched once and
//! kept while some slot uses them; the default mannequin for every slot whose model is missing,
//! loading or broken, with a sentence saying why for the page and the dashboard.

use std::collections::HashMap;

use shared::show::ShowState;

/// Where a library model stands on this page.
#[derive(Debug)]
pub enum ModelState<T> {
    /// Being fetched and read.
    Loading,
    /// Ready to draw.
    Ready(T),
    /// Cannot be drawn, and why.
    Failed(String),
}

/// What a slot draws.
#[derive(Debug, PartialEq)]
pub enum SlotModel<'a, T> {
    /// The default mannequin (no model chosen, or the chosen one is still loading).
    Default,
    /// A library model.
    Model(&'a T),
    /// The default mannequin in place of a model that cannot be drawn.
    Fallback(&'a str),
}

#[derive(Debug)]
struct Entry<T> {
    size_bytes: u64,
    state: ModelState<T>,
}

/// The page's loaded library models, by file name.
#[derive(Debug)]
pub struct StageModels<T> {
    entries: HashMap<String, Entry<T>>,
}

impl<T> Default for StageModels<T> {
    fn default() -> Self {
        Self {
            entries: HashMap::new(),
        }
    }
}

impl<T> StageModels<T> {
    /// Follows a new show: returns the models to fetch now (asked for by a slot, and new or
    /// changed in the library) and the loaded models no slot uses any more (to free).
    pub fn follow(&mut self, show: &ShowState) -> (Vec<String>, Vec<T>) {
        let mut fetch = Vec::new();
        for name in show.slots.iter().filter_map(|s| s.model.as_ref()) {
            let Some(info) = show.models.iter().find(|m| &m.name == name) else {
                continue; // Not in the library: `slot` says so.
            };
            if let Some(problem) = &info.problem {
                // The bridge found it broken: no fetch, the reason is the bridge's.
                self.entries.insert(
                    name.clone(),
                    Entry {
                        size_bytes: info.size_bytes,
                        state: ModelState::Failed(problem.clone()),
                    },
                );
                continue;
            }
            let stale = self
                .entries
                .get(name)
                .is_none_or(|e| e.size_bytes != info.size_bytes);
            if stale && !fetch.contains(name) {
                self.entries.insert(
                    name.clone(),
                    Entry {
                        size_bytes: info.size_bytes,
                        state: ModelState::Loading,
                    },
                );
                fetch.push(name.clone());
            }
        }
        let used = |name: &str| show.slots.iter().any(|s| s.model.as_deref() == Some(name));
        let unused: Vec<String> = self
            .entries
            .keys()
            .filter(|name| !used(name))
            .cloned()
            .collect();
        let freed = unused
            .into_iter()
            .filter_map(|name| match self.entries.remove(&name)?.state {
                ModelState::Ready(model) => Some(model),
                _ => None,
            })
            .collect();
        (fetch, freed)
    }

    /// A model that is ready, to change in place (a texture decoded after it loaded).
    pub fn ready_mut(&mut self, name: &str) -> Option<&mut T> {
        match self.entries.get_mut(name).map(|e| &mut e.state) {
            Some(ModelState::Ready(model)) => Some(model),
            _ => None,
        }
    }

    /// A fetch finished. A result for a model no longer wanted is returned to be freed.
    pub fn loaded(&mut self, name: &str, result: Result<T, String>) -> Option<T> {
        match self.entries.get_mut(name) {
            Some(entry) if matches!(entry.state, ModelState::Loading) => {
                entry.state = match result {
                    Ok(model) => ModelState::Ready(model),
                    Err(reason) => ModelState::Failed(reason),
                };
                None
            }
            _ => result.ok(),
        }
    }

    /// What slot `index` draws under `show`.
    pub fn slot<'a>(&'a self, show: &'a ShowState, index: usize) -> SlotModel<'a, T> {
        let Some(name) = show.slots.get(index).and_then(|s| s.model.as_deref()) else {
            return SlotModel::Default;
        };
        match self.entries.get(name).map(|e| &e.state) {
            Some(ModelState::Ready(model)) => SlotModel::Model(model),
            Some(ModelState::Loading) => SlotModel::Default,
            Some(ModelState::Failed(reason)) => SlotModel::Fallback(reason),
            None => SlotModel::Fallback("it is not in the bridge's model library"),
        }
    }

    /// One sentence per slot that cannot show its model.
    pub fn problems(&self, show: &ShowState) -> Vec<String> {
        (0..show.slots.len())
            .filter_map(|index| match self.slot(show, index) {
                SlotModel::Fallback(reason) => Some(format!(
                    "Slot {}: {} cannot be shown ({reason}); the default avatar stands in",
                    index + 1,
                    show.slots[index].model.as_deref().unwrap_or("?"),
                )),
                _ => None,
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use shared::show::ModelInfo;

    use super::*;

    fn show_with(models: &[(&str, u64)], slots: &[(usize, &str)]) -> ShowState {
        let mut show = ShowState {
            models: models
                .iter()
                .map(|(name, size)| ModelInfo {
                    name: (*name).to_owned(),
                    size_bytes: *size,
                    problem: None,
                })
                .collect(),
            ..ShowState::default()
        };
        for (slot, name) in slots {
            show.slots[*slot].model = Some((*name).to_owned());
        }
        show
    }

    #[test]
    fn models_are_fetched_once_drawn_when_ready_and_freed_when_unused() {
        let mut models = StageModels::<u32>::default();
        let show = show_with(
            &[("a.glb", 10), ("b.glb", 20)],
            &[(0, "a.glb"), (3, "a.glb")],
        );
        assert_eq!(models.follow(&show), (vec!["a.glb".to_owned()], vec![]));
        assert_eq!(models.follow(&show).0, Vec::<String>::new(), "fetched once");
        assert_eq!(models.slot(&show, 0), SlotModel::Default, "loading");
        assert_eq!(models.loaded("a.glb", Ok(7)), None);
        assert_eq!(models.slot(&show, 3), SlotModel::Model(&7));
        assert_eq!(models.slot(&show, 1), SlotModel::Default);

        // Replaced in the library (another size): fetched again.
        let changed = show_with(&[("a.glb", 11)], &[(0, "a.glb")]);
        assert_eq!(models.follow(&changed).0, vec!["a.glb".to_owned()]);
        models.loaded("a.glb", Ok(8));
        // No slot uses it any more: handed back to be freed.
        let none = show_with(&[("a.glb", 11)], &[]);
        assert_eq!(models.follow(&none), (vec![], vec![8]));
        // A late answer for an unwanted model is handed back too.
        assert_eq!(models.loaded("a.glb", Ok(9)), Some(9));
    }

    #[test]
    fn broken_and_missing_models_fall_back_with_a_reason() {
        let mut models = StageModels::<u32>::default();
        let show = show_with(&[("bad.glb", 5)], &[(1, "bad.glb"), (2, "gone.vrm")]);
        assert_eq!(models.follow(&show).0, vec!["bad.glb".to_owned()]);
        models.loaded(
            "bad.glb",
            Err("not a readable glTF/GLB/VRM file: EOF".to_owned()),
        );
        assert_eq!(
            models.slot(&show, 1),
            SlotModel::Fallback("not a readable glTF/GLB/VRM file: EOF")
        );
        assert_eq!(
            models.problems(&show),
            vec![
                "Slot 2: bad.glb cannot be shown (not a readable glTF/GLB/VRM file: EOF); \
                 the default avatar stands in"
                    .to_owned(),
                "Slot 3: gone.vrm cannot be shown (it is not in the bridge's model library); \
                 the default avatar stands in"
                    .to_owned(),
            ]
        );
    }
}
