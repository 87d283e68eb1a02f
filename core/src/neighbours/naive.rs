//! O(N²) neighbour search: the oracle that [`super::GridSearch`] is tested against.

use super::{NeighbourLists, NeighbourSearch, PointSet};
use crate::Real;

#[derive(Default, Debug, Clone, Copy)]
pub struct NaiveSearch;

impl NeighbourSearch for NaiveSearch {
    fn search(&mut self, query: PointSet, target: PointSet, exclude_self: bool, skin: Real, out: &mut NeighbourLists) {
        out.clear();
        let mut list = Vec::new();
        for i in 0..query.x.len() {
            list.clear();
            for j in 0..target.x.len() {
                if exclude_self && i == j {
                    continue;
                }
                let reach = query.h[i].max(target.h[j]) + skin;
                if (query.x[i] - target.x[j]).norm_squared() < reach * reach {
                    list.push(j as u32);
                }
            }
            out.push_list(&list);
        }
    }
}
