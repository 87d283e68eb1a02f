use super::*;
use crate::Vec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn sorted_lists(lists: &NeighbourLists) -> Vec<Vec<u32>> {
    (0..lists.len())
        .map(|i| {
            let mut l = lists.of(i).to_vec();
            l.sort_unstable();
            l
        })
        .collect()
}

fn assert_grid_matches_oracle(x: &[Vec3], h: &[Real], skin: Real) {
    let set = PointSet { x, h };
    let (mut fast, mut slow) = (NeighbourLists::default(), NeighbourLists::default());
    GridSearch::default().search(set, set, true, skin, &mut fast);
    NaiveSearch.search(set, set, true, skin, &mut slow);
    assert_eq!(sorted_lists(&fast), sorted_lists(&slow));
    assert!(slow.pair_count() > 0, "test input has no pairs");
}

#[test]
fn grid_matches_oracle_on_uniform_random_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let x: Vec<Vec3> = (0..1500).map(|_| Vec3::new(rng.gen(), rng.gen(), rng.gen())).collect();
    let h = vec![0.08; x.len()];
    assert_grid_matches_oracle(&x, &h, 0.0);
    assert_grid_matches_oracle(&x, &h, 0.02);
}

#[test]
fn grid_matches_oracle_on_clustered_mixed_size_points() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let centres = [Vec3::new(0.1, 0.1, 0.1), Vec3::new(-2.0, 0.5, 3.0), Vec3::new(0.12, 0.1, 0.1)];
    let mut x = Vec::new();
    let mut h = Vec::new();
    for (k, c) in centres.iter().enumerate() {
        for _ in 0..500 {
            let d = Vec3::new(rng.gen::<Real>() - 0.5, rng.gen::<Real>() - 0.5, rng.gen::<Real>() - 0.5);
            x.push(c + d * 0.1);
            // Mixed sizes: pairs must be found when |xij| < max(hi, hj).
            h.push(if k == 1 { 0.03 } else { 0.01 + 0.02 * rng.gen::<Real>() });
        }
    }
    // Coincident points and points on cell borders.
    x.push(x[0]);
    h.push(0.02);
    x.push(Vec3::new(0.0, 0.0, 0.0));
    h.push(0.02);
    assert_grid_matches_oracle(&x, &h, 0.0);
    assert_grid_matches_oracle(&x, &h, 0.005);
}

#[test]
fn grid_handles_far_away_points() {
    let x = vec![Vec3::new(1e9, 0.0, 0.0), Vec3::new(1e9 + 0.01, 0.0, 0.0), Vec3::new(-1e9, 5.0, 0.0), Vec3::zeros()];
    let h = vec![0.05; 4];
    assert_grid_matches_oracle(&x, &h, 0.0);
}

#[test]
fn cross_query_matches_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let q: Vec<Vec3> = (0..300).map(|_| Vec3::new(rng.gen(), rng.gen(), rng.gen())).collect();
    let t: Vec<Vec3> = (0..700).map(|_| Vec3::new(rng.gen(), rng.gen(), rng.gen())).collect();
    let (hq, ht) = (vec![0.1; q.len()], vec![0.07; t.len()]);
    let (mut fast, mut slow) = (NeighbourLists::default(), NeighbourLists::default());
    let (qs, ts) = (PointSet { x: &q, h: &hq }, PointSet { x: &t, h: &ht });
    GridSearch::default().search(qs, ts, false, 0.0, &mut fast);
    NaiveSearch.search(qs, ts, false, 0.0, &mut slow);
    assert_eq!(sorted_lists(&fast), sorted_lists(&slow));
}

#[test]
fn zorder_permutation_is_a_permutation_grouping_cells() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let x: Vec<Vec3> = (0..1000).map(|_| Vec3::new(rng.gen(), rng.gen(), rng.gen())).collect();
    let ids: Vec<u32> = (0..1000).rev().collect();
    let order = zorder_permutation(&x, &ids, 0.1);
    let mut seen = order.clone();
    seen.sort_unstable();
    assert_eq!(seen, (0..1000).collect::<Vec<u32>>());
    // Any subset, in any order, comes out in the order the whole set does.
    let subset: Vec<usize> = (0..1000).filter(|k| k % 3 != 0).rev().collect();
    let (sx, sids): (Vec<Vec3>, Vec<u32>) = subset.iter().map(|&k| (x[k], ids[k])).unzip();
    let sub_order: Vec<u32> = zorder_permutation(&sx, &sids, 0.1).iter().map(|&k| sids[k as usize]).collect();
    let whole: Vec<u32> = order.iter().map(|&k| ids[k as usize]).filter(|id| sids.contains(id)).collect();
    assert_eq!(sub_order, whole);
}

#[test]
fn lists_that_follow_a_removal_match_a_new_search() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let x: Vec<Vec3> = (0..800).map(|_| Vec3::new(rng.gen(), rng.gen(), rng.gen())).collect();
    let h: Vec<Real> = (0..x.len()).map(|_| 0.05 + 0.05 * rng.gen::<Real>()).collect();
    let walls: Vec<Vec3> = (0..200).map(|_| Vec3::new(rng.gen(), 0.0, rng.gen())).collect();
    let wall_h = vec![0.08; walls.len()];
    let search = |x: &[Vec3], h: &[Real], target: Option<(&[Vec3], &[Real])>| {
        let mut out = NeighbourLists::default();
        let query = PointSet { x, h };
        match target {
            None => GridSearch::default().search(query, query, true, 0.01, &mut out),
            Some((tx, th)) => GridSearch::default().search(query, PointSet { x: tx, h: th }, false, 0.01, &mut out),
        }
        out
    };
    let (mut fluid, mut wall) = (search(&x, &h, None), search(&x, &h, Some((&walls, &wall_h))));
    let kept: Vec<u32> = (0..x.len() as u32).filter(|i| i % 3 != 1 && *i != 0).collect();
    fluid.retain(&kept, true);
    wall.retain(&kept, false);
    let (x2, h2): (Vec<Vec3>, Vec<Real>) = kept.iter().map(|&k| (x[k as usize], h[k as usize])).unzip();
    assert_eq!(sorted_lists(&fluid), sorted_lists(&search(&x2, &h2, None)));
    assert_eq!(sorted_lists(&wall), sorted_lists(&search(&x2, &h2, Some((&walls, &wall_h)))));
    assert!(fluid.pair_count() > 0 && wall.pair_count() > 0);
}

#[test]
fn exact_pairs_at_build_are_the_refreshed_candidates_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    // More points than one parallel chunk, mixed sizes, and a wall set.
    let x: Vec<Vec3> = (0..3000).map(|_| Vec3::new(rng.gen(), rng.gen(), 0.3 * rng.gen::<Real>())).collect();
    let h: Vec<Real> = (0..x.len()).map(|k| if k % 7 == 0 { 0.09 } else { 0.06 }).collect();
    let walls: Vec<Vec3> = (0..400).map(|_| Vec3::new(rng.gen(), 0.0, rng.gen())).collect();
    let wall_h = vec![0.06; walls.len()];
    let (fluid, wall) = (PointSet { x: &x, h: &h }, PointSet { x: &walls, h: &wall_h });
    for (target, exclude_self) in [(fluid, true), (wall, false)] {
        let mut grid = GridSearch::default();
        grid.build(target, 0.09);
        let (mut candidates, mut refreshed, mut exact) =
            (NeighbourLists::default(), PairLists::default(), PairLists::default());
        grid.query(fluid, target, exclude_self, 0.0, &mut candidates);
        refreshed.refresh(&candidates, fluid, target);
        grid.query_pairs(fluid, target, exclude_self, &mut exact);
        assert!(exact.pair_count() > 0);
        assert_eq!(exact.pair_count(), refreshed.pair_count());
        for i in 0..x.len() {
            let ((ja, ra), (jb, rb)) = (exact.of(i), refreshed.of(i));
            assert_eq!(ja, jb, "neighbours of {i}");
            assert!(ra.iter().zip(rb).all(|(a, b)| a.to_bits() == b.to_bits()), "distances of {i}");
        }
    }
}
