//! Contacts between robots from the states they publish: the rule the dispatcher and the
//! formation's leader both count collisions by.

use std::collections::HashSet;

use ferrobot_core::Vec2;

/// Which pairs of robots touch, how often they began to, and the smallest gap seen.
#[derive(Debug)]
pub(crate) struct Contacts {
    touching: HashSet<(String, String)>,
    /// Times two footprints began to overlap.
    pub collisions: u32,
    /// The smallest gap between two footprints seen (m); infinite before any pair.
    pub min_clearance_m: f64,
}

impl Contacts {
    /// Nothing seen yet.
    pub fn new() -> Contacts {
        Contacts { touching: HashSet::new(), collisions: 0, min_clearance_m: f64::INFINITY }
    }

    /// Takes one instant's robots (name, centre, footprint radius). A pair whose footprints
    /// overlap by more than 1 cm (slack for the states' timing) counts once until they part.
    pub fn measure(&mut self, placed: &[(String, Vec2, f64)]) {
        for i in 0..placed.len() {
            for j in i + 1..placed.len() {
                let gap = placed[i].1.distance(placed[j].1) - placed[i].2 - placed[j].2;
                self.min_clearance_m = self.min_clearance_m.min(gap);
                let pair = (placed[i].0.clone(), placed[j].0.clone());
                if gap < -0.01 {
                    if self.touching.insert(pair) {
                        self.collisions += 1;
                    }
                } else if gap > 0.01 {
                    self.touching.remove(&pair);
                }
            }
        }
    }
}
