//! Removing particles: the one compaction of the particle arrays and the film's bonds,
//! used by every rule that takes particles out of the scene (escaped air, absorbed film).

use crate::grid::Neighbours;
use crate::particles::Kind;
use crate::simulation::Simulation;

impl Simulation {
    /// Removes the particles marked in `remove`, keeping the others in order, and
    /// renumbers the bonds (those to a removed particle go with it). Returns how many
    /// were removed.
    pub(crate) fn remove_particles(&mut self, remove: &[bool]) -> usize {
        let keep: Vec<bool> = remove.iter().map(|r| !r).collect();
        let mut new_index = vec![u32::MAX; remove.len()];
        let mut w = 0u32;
        for (i, &k) in keep.iter().enumerate() {
            if k {
                new_index[i] = w;
                w += 1;
            }
        }
        let removed = remove.len() - w as usize;
        if removed == 0 {
            return 0;
        }
        self.particles.retain(&keep);
        self.bonds.compact(&keep, &new_index);
        self.skin
            .get_mut()
            .unwrap_or_else(|e| e.into_inner())
            .compact(&keep, &new_index);
        removed
    }

    /// Air is deleted when it has left the bubble's region, the sphere of radius `2 R` about
    /// its initial centre (the model holds no atmosphere for it, MODEL.md section 2), or when
    /// it is a fragment: fewer air neighbours within `re` than `fragment_fraction` of a full
    /// lattice's, a pocket too small for the air's PPE to resolve (its number density comes
    /// from the water around it). Air never enters the water's PPE, so deleting it takes
    /// nothing from the water. Air sits at the end of the arrays, so no other particle moves.
    pub(crate) fn delete_escaped_air(&mut self, nb: &Neighbours, fragment_fraction: f64) {
        let Some((c, radius)) = self.spec.geometry.bubble() else { return };
        let full = crate::surface_tension::lattice_fractions(self.spec.numerics.re_over_l0).0 - 1.0;
        let min_air = fragment_fraction * full;
        let p = &self.particles;
        let Some(first) = p.kind.iter().position(|k| *k == Kind::Air) else { return };
        let keep: Vec<bool> = (first..p.len())
            .map(|i| {
                let air_nbrs = nb.of(i).0.iter().filter(|&&j| p.kind[j as usize] == Kind::Air).count() as f64;
                p.position[i].distance(c) <= 2.0 * radius && air_nbrs >= min_air
            })
            .collect();
        if keep.iter().all(|&k| k) {
            return;
        }
        let remove: Vec<bool> = (0..p.len()).map(|i| i >= first && !keep[i - first]).collect();
        self.counters.air_deleted += self.remove_particles(&remove) as u64;
    }
}
