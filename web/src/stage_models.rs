//! Which library files a stage page draws: the models the show's slots ask for and the set its
//! output asks for, fetched once and kept while wanted; the default mannequin for every slot
//! whose model is missing, loading or broken (and no set for a set that is), with a sentence
//! saying why for the page and the dashboard.

use std::collections::HashMap;

use shared::show::ShowState;

/// Where a library file stands on this page.
#[derive(Debug)]
pub enum ModelState<T> {
    /// Being fetched and read.
    Loading,
    /// Ready to draw.
    Ready(T),
    /// Cannot be drawn, and why.
    Failed(String),
}

/// What a slot draws (or whether the set is drawn).
#[derive(Debug, PartialEq)]
pub enum SlotModel<'a, T> {
    /// The default mannequin (no model chosen, or the chosen one is still loading); no set.
    Default,
    /// A library file.
    Model(&'a T),
    /// The default mannequin (no set) in place of a file that cannot be drawn.
    Fallback(&'a str),
}

#[derive(Debug)]
struct Entry<T> {
    size_bytes: u64,
    state: ModelState<T>,
}

/// A library's listing of one file: its size and, if the bridge found it broken, why.
pub type Listed<'a> = Option<(u64, Option<&'a str>)>;

/// The page's loaded files of one library, by file name.
#[derive(Debug)]
pub struct StageModels<T> {
    entries: HashMap<String, Entry<T>>,
    /// What was wanted when the page last looked (`None`: look again).
    wanted: Option<Vec<String>>,
}

impl<T> Default for StageModels<T> {
    fn default() -> Self {
        Self {
            entries: HashMap::new(),
            wanted: None,
        }
    }
}

/// The models a stage page wants: those the show's slots ask for, and those still drawn while
/// a crossfade takes them away (`kept`), each once.
pub fn models_wanted<'a>(show: &'a ShowState, kept: impl Iterator<Item = &'a str>) -> Vec<String> {
    let mut wanted: Vec<String> = Vec::new();
    for name in show
        .slots
        .iter()
        .filter_map(|s| s.model.as_deref())
        .chain(kept)
    {
        if !wanted.iter().any(|w| w == name) {
            wanted.push(name.to_owned());
        }
    }
    wanted
}

/// The sets a stage page wants: its output's, and the one still drawn while a fade takes it
/// away.
pub fn sets_wanted(output_set: Option<String>, drawn: Option<String>) -> Vec<String> {
    let mut wanted: Vec<String> = output_set.into_iter().collect();
    wanted.extend(drawn);
    wanted.dedup();
    wanted
}

/// How `show` lists a model of its library.
pub fn model_listing<'a>(show: &'a ShowState) -> impl Fn(&str) -> Listed<'a> + 'a {
    move |name: &str| {
        let info = show.models.iter().find(|m| m.name == name)?;
        Some((info.size_bytes, info.problem.as_deref()))
    }
}

/// How `show` lists a set of its library.
pub fn set_listing<'a>(show: &'a ShowState) -> impl Fn(&str) -> Listed<'a> + 'a {
    move |name: &str| {
        let info = show.sets.iter().find(|s| s.name == name)?;
        Some((info.size_bytes, info.problem.as_deref()))
    }
}

impl<T> StageModels<T> {
    /// Follows the files `wanted` whenever that changes (or after [`StageModels::look_again`]):
    /// the names to fetch with their sizes, and the loaded files no longer wanted (to free).
    pub fn follow_wanted<'a>(
        &mut self,
        wanted: Vec<String>,
        listing: impl Fn(&str) -> Listed<'a>,
    ) -> (Vec<(String, u64)>, Vec<T>) {
        if self.wanted.as_ref() == Some(&wanted) {
            return (Vec::new(), Vec::new());
        }
        let names: Vec<&str> = wanted.iter().map(String::as_str).collect();
        let (fetch, freed) = self.follow_files(&names, &listing);
        let fetch = fetch
            .into_iter()
            .map(|name| {
                let size_bytes = listing(&name).map_or(0, |(size_bytes, _)| size_bytes);
                (name, size_bytes)
            })
            .collect();
        self.wanted = Some(wanted);
        (fetch, freed)
    }

    /// Looks at what is wanted again at the next [`StageModels::follow_wanted`] (a new show:
    /// a file of the same name may have changed).
    pub fn look_again(&mut self) {
        self.wanted = None;
    }

    /// Follows the files `wanted` now, as `listing` lists them (`None`: not in the library):
    /// returns those to fetch (new or changed) and the loaded ones no longer wanted (to free).
    pub fn follow_files<'a>(
        &mut self,
        wanted: &[&str],
        listing: impl Fn(&str) -> Listed<'a>,
    ) -> (Vec<String>, Vec<T>) {
        let mut fetch = Vec::new();
        for &name in wanted {
            let Some((size_bytes, problem)) = listing(name) else {
                continue; // Not in the library: `file` says so.
            };
            if let Some(problem) = problem {
                // The bridge found it broken: no fetch, the reason is the bridge's.
                self.entries.insert(
                    name.to_owned(),
                    Entry {
                        size_bytes,
                        state: ModelState::Failed(problem.to_owned()),
                    },
                );
                continue;
            }
            let stale = self
                .entries
                .get(name)
                .is_none_or(|e| e.size_bytes != size_bytes);
            if stale && !fetch.iter().any(|f| f == name) {
                self.entries.insert(
                    name.to_owned(),
                    Entry {
                        size_bytes,
                        state: ModelState::Loading,
                    },
                );
                fetch.push(name.to_owned());
            }
        }
        let unused: Vec<String> = self
            .entries
            .keys()
            .filter(|name| !wanted.contains(&name.as_str()))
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

    /// A file that is ready.
    pub fn ready(&self, name: &str) -> Option<&T> {
        match self.entries.get(name).map(|e| &e.state) {
            Some(ModelState::Ready(model)) => Some(model),
            _ => None,
        }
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
        match show.slots.get(index).and_then(|s| s.model.as_deref()) {
            None => SlotModel::Default,
            Some(name) => self.file(name, "it is not in the bridge's model library"),
        }
    }

    /// Where the file `name` stands; `missing` is the reason when it is not listed at all.
    pub fn file<'a>(&'a self, name: &str, missing: &'static str) -> SlotModel<'a, T> {
        match self.entries.get(name).map(|e| &e.state) {
            Some(ModelState::Ready(model)) => SlotModel::Model(model),
            Some(ModelState::Loading) => SlotModel::Default,
            Some(ModelState::Failed(reason)) => SlotModel::Fallback(reason),
            None => SlotModel::Fallback(missing),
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

    impl<T> StageModels<T> {
        /// Follows the models `show`'s slots ask for, as the stage does (without crossfades).
        fn follow(&mut self, show: &ShowState) -> (Vec<String>, Vec<T>) {
            let wanted: Vec<&str> = show
                .slots
                .iter()
                .filter_map(|s| s.model.as_deref())
                .collect();
            self.follow_files(&wanted, |name| {
                let info = show.models.iter().find(|m| m.name == name)?;
                Some((info.size_bytes, info.problem.as_deref()))
            })
        }
    }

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
    fn a_page_follows_what_it_wants_once_per_change() {
        let mut models = StageModels::<u32>::default();
        let mut show = show_with(
            &[("a.glb", 10), ("b.glb", 20)],
            &[(0, "a.glb"), (1, "a.glb")],
        );
        let wanted =
            |show: &ShowState, kept: &[&'static str]| models_wanted(show, kept.iter().copied());
        assert_eq!(wanted(&show, &["b.glb", "a.glb"]), ["a.glb", "b.glb"]);
        let (fetch, _) = models.follow_wanted(wanted(&show, &[]), model_listing(&show));
        assert_eq!(fetch, [("a.glb".to_owned(), 10)]);
        models.loaded("a.glb", Ok(1));
        // The same wanted again: nothing to do, not even a look at the listing.
        assert_eq!(
            models.follow_wanted(wanted(&show, &[]), |_| panic!("looked")),
            (vec![], vec![])
        );
        // A new show revision: looked at again (a.glb was replaced: another size).
        show.models[0].size_bytes = 11;
        models.look_again();
        let (fetch, _) = models.follow_wanted(wanted(&show, &[]), model_listing(&show));
        assert_eq!(fetch, [("a.glb".to_owned(), 11)]);
        assert_eq!(
            sets_wanted(Some("s.glb".into()), Some("s.glb".into())),
            ["s.glb"]
        );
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
