//! The blackboard: typed entries shared by the nodes of a tree, with SubTree remapping.

use crate::{BtError, PortType, PortValue, ScriptEnums, Value};
use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, Mutex, MutexGuard};

/// One entry: its value, the type fixed when it was created, and a counter bumped on every
/// write (what `SkipUnlessUpdated` and `WasEntryUpdated` compare).
#[derive(Clone, Debug)]
pub struct Entry {
    /// The current value.
    pub value: Value,
    /// The type fixed at creation; later writes are converted to it or rejected.
    pub port_type: PortType,
    /// Incremented on every write, starting at 1 for the first one.
    pub sequence_id: u64,
}

struct Inner {
    entries: Mutex<HashMap<String, Entry>>,
    parent: Option<Blackboard>,
    /// SubTree port name → key in the parent blackboard.
    remap: HashMap<String, String>,
    /// `_autoremap="true"`: every non-private key (not starting with `_`) falls through to the parent.
    autoremap: bool,
}

/// A shared, cheaply clonable handle to a blackboard.
///
/// Keys starting with `@` address the root blackboard from inside any SubTree. A SubTree's
/// blackboard sees its parent only through its port remapping, or for every key not starting
/// with `_` when `_autoremap` is set, exactly as in BT.CPP 4.
///
/// ```
/// use ferrobot_bt::{Blackboard, Value};
/// let bb = Blackboard::new();
/// bb.set("speed", Value::Double(0.5))?;
/// bb.set("speed", Value::Str("0.75".into()))?; // converted to the entry's type
/// assert_eq!(bb.get_as::<f64>("speed"), Some(0.75));
/// assert!(bb.set("speed", Value::Str("fast".into())).is_err());
/// # Ok::<(), ferrobot_bt::BtError>(())
/// ```
#[derive(Clone)]
pub struct Blackboard(Arc<Inner>);

impl Default for Blackboard {
    fn default() -> Self {
        Blackboard::new()
    }
}

impl std::fmt::Debug for Blackboard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Blackboard").field("entries", &self.local_keys()).finish()
    }
}

impl Blackboard {
    /// An empty root blackboard.
    pub fn new() -> Blackboard {
        Blackboard(Arc::new(Inner {
            entries: Mutex::new(HashMap::new()),
            parent: None,
            remap: HashMap::new(),
            autoremap: false,
        }))
    }

    /// A SubTree's blackboard: `remap` maps its port names to the parent's keys.
    pub fn child(parent: &Blackboard, remap: HashMap<String, String>, autoremap: bool) -> Blackboard {
        Blackboard(Arc::new(Inner {
            entries: Mutex::new(HashMap::new()),
            parent: Some(parent.clone()),
            remap,
            autoremap,
        }))
    }

    fn lock(&self) -> MutexGuard<'_, HashMap<String, Entry>> {
        // A panic in user code while holding the lock leaves consistent data: keep going.
        self.0.entries.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// The root of the SubTree chain.
    pub fn root(&self) -> Blackboard {
        let mut bb = self.clone();
        while let Some(parent) = bb.0.parent.clone() {
            bb = parent;
        }
        bb
    }

    /// Finds which blackboard holds `key` and under which name.
    fn resolve(&self, key: &str) -> Option<(Blackboard, String)> {
        if let Some(stripped) = key.strip_prefix('@') {
            let root = self.root();
            return root.lock().contains_key(stripped).then(|| (root.clone(), stripped.to_string()));
        }
        if self.lock().contains_key(key) {
            return Some((self.clone(), key.to_string()));
        }
        let parent = self.0.parent.as_ref()?;
        if let Some(outer) = self.0.remap.get(key) {
            parent.resolve(outer)
        } else if self.0.autoremap && !key.starts_with('_') {
            parent.resolve(key)
        } else {
            None
        }
    }

    /// Where a new entry for `key` must be created (remapped keys live in the parent).
    fn owner_for_create(&self, key: &str) -> (Blackboard, String) {
        if let Some(stripped) = key.strip_prefix('@') {
            return (self.root(), stripped.to_string());
        }
        match &self.0.parent {
            Some(parent) if self.0.remap.contains_key(key) => parent.owner_for_create(&self.0.remap[key]),
            Some(parent) if self.0.autoremap && !key.starts_with('_') => parent.owner_for_create(key),
            _ => (self.clone(), key.to_string()),
        }
    }

    /// Identifies the entry `key` refers to (which blackboard, which name) without needing it to
    /// exist: used at load time to check that every port sharing an entry agrees on its type.
    pub(crate) fn canonical(&self, key: &str) -> (usize, String) {
        let id = |bb: &Blackboard| Arc::as_ptr(&bb.0) as usize;
        if let Some(stripped) = key.strip_prefix('@') {
            return (id(&self.root()), stripped.to_string());
        }
        if self.lock().contains_key(key) {
            return (id(self), key.to_string());
        }
        match &self.0.parent {
            Some(parent) if self.0.remap.contains_key(key) => parent.canonical(&self.0.remap[key]),
            Some(parent) if self.0.autoremap && !key.starts_with('_') => parent.canonical(key),
            _ => (id(self), key.to_string()),
        }
    }

    /// `true` when `key` resolves to an entry (here or through remapping).
    pub fn contains(&self, key: &str) -> bool {
        self.resolve(key).is_some()
    }

    /// The value of `key`, if the entry exists.
    pub fn get(&self, key: &str) -> Option<Value> {
        let (bb, name) = self.resolve(key)?;
        let entries = bb.lock();
        entries.get(&name).map(|e| e.value.clone())
    }

    /// The whole entry (value, type, sequence id).
    pub fn entry(&self, key: &str) -> Option<Entry> {
        let (bb, name) = self.resolve(key)?;
        let entries = bb.lock();
        entries.get(&name).cloned()
    }

    /// The value converted to `T` (strings are parsed).
    pub fn get_as<T: PortValue>(&self, key: &str) -> Option<T> {
        self.get(key).and_then(|v| T::from_value(&v))
    }

    /// Writes `key`, creating the entry (typed by the value) when it does not exist.
    pub fn set(&self, key: &str, value: Value) -> Result<(), BtError> {
        self.set_with_enums(key, value, &ScriptEnums::new())
    }

    /// Writes a typed value.
    pub fn set_as<T: PortValue>(&self, key: &str, value: T) -> Result<(), BtError> {
        self.set(key, value.into_value())
    }

    pub(crate) fn set_with_enums(&self, key: &str, value: Value, enums: &ScriptEnums) -> Result<(), BtError> {
        let (bb, name) = self.resolve(key).unwrap_or_else(|| self.owner_for_create(key));
        let mut entries = bb.lock();
        match entries.get_mut(&name) {
            Some(entry) => {
                entry.value = entry
                    .port_type
                    .coerce(value, enums)
                    .map_err(|message| BtError::Blackboard { key: key.to_string(), message })?;
                entry.sequence_id += 1;
            }
            None => {
                let port_type = value.port_type();
                entries.insert(name, Entry { value, port_type, sequence_id: 1 });
            }
        }
        Ok(())
    }

    /// Creates (or retypes an empty) entry with a declared type and no value.
    pub fn declare(&self, key: &str, port_type: PortType) {
        let (bb, name) = self.resolve(key).unwrap_or_else(|| self.owner_for_create(key));
        let mut entries = bb.lock();
        let entry =
            entries.entry(name).or_insert(Entry { value: Value::Empty, port_type: PortType::Any, sequence_id: 0 });
        if matches!(entry.value, Value::Empty) {
            entry.port_type = port_type;
        }
    }

    /// Writes a value in this blackboard itself, typed `Any` (SubTree literal ports).
    pub(crate) fn set_local_untyped(&self, key: &str, value: Value) {
        self.lock().insert(key.to_string(), Entry { value, port_type: PortType::Any, sequence_id: 1 });
    }

    /// Removes `key`; `true` if it existed.
    pub fn unset(&self, key: &str) -> bool {
        match self.resolve(key) {
            Some((bb, name)) => bb.lock().remove(&name).is_some(),
            None => false,
        }
    }

    /// The keys stored in this blackboard itself (not its parents), sorted.
    pub fn local_keys(&self) -> Vec<String> {
        let mut keys: Vec<String> = self.lock().keys().cloned().collect();
        keys.sort();
        keys
    }

    /// A sorted copy of this blackboard's own entries.
    pub fn snapshot(&self) -> BTreeMap<String, Value> {
        self.lock().iter().map(|(k, e)| (k.clone(), e.value.clone())).collect()
    }
}
