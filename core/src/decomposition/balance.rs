//! Load balance by measured time: at a redistribution, when the busiest rank
//! worked more than [`IMBALANCE_LIMIT`] times the mean since the last one, the
//! cuts move so that each slab holds the same share of the measured cost. A
//! rank's cost is its busy time (wall time outside the exchange, where it
//! waits for the others) spread evenly over its own particles; the ranks'
//! costs are binned along the axis on the grid's cells, summed on rank 0 in
//! rank order, and the new cuts broadcast. Where the cuts lie never changes a
//! result (module docs of [`super`]), only who computes what.

use crate::Real;

/// Busiest over mean busy time above which the cuts move.
pub const IMBALANCE_LIMIT: f64 = 1.1;
/// Most bins along the axis (wider bins, on multiples of the cell, beyond it).
pub const MAX_BINS: usize = 1 << 16;

/// Inner cuts that split the binned `cost` (bin k spans origin + k·bin …
/// origin + (k+1)·bin) into `ranks` equal shares, on bin boundaries and
/// strictly increasing.
pub fn cuts_for(cost: &[f64], origin: Real, bin: Real, ranks: usize) -> Vec<Real> {
    let total: f64 = cost.iter().sum();
    let mut cuts = Vec::with_capacity(ranks.saturating_sub(1));
    let (mut acc, mut k) = (0.0, 0usize);
    for r in 1..ranks {
        let target = total * r as f64 / ranks as f64;
        while k < cost.len() && acc + cost[k] <= target {
            acc += cost[k];
            k += 1;
        }
        // The boundary nearest the target: before or after bin k.
        let after = k < cost.len() && (acc + cost[k] - target) < (target - acc);
        let boundary = if after { k + 1 } else { k };
        let cut = origin + boundary as Real * bin;
        let floor = cuts.last().map_or(Real::NEG_INFINITY, |&c: &Real| c + bin);
        cuts.push(cut.max(floor));
    }
    cuts
}

/// `n` bins of width `bin` (a multiple of `cell`) covering `lo ..= hi`.
pub fn bins(lo: Real, hi: Real, cell: Real) -> (usize, Real) {
    let cells = (((hi - lo) / cell).floor() as usize + 1).max(1);
    let per_bin = cells.div_ceil(MAX_BINS);
    (cells.div_ceil(per_bin), cell * per_bin as Real)
}

pub fn encode(values: &[f64]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

pub fn decode(bytes: &[u8]) -> Vec<f64> {
    bytes.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes"))).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cuts_split_the_cost_evenly() {
        // Ten bins of 0.1 m; the first half costs three times the second.
        let cost: Vec<f64> = (0..10).map(|k| if k < 5 { 3.0 } else { 1.0 }).collect();
        let cuts = cuts_for(&cost, 0.0, 0.1, 2);
        assert_eq!(cuts.len(), 1);
        assert!((cuts[0] - 0.3).abs() < 1e-12 || (cuts[0] - 0.4).abs() < 1e-12, "{cuts:?}");
        let even = cuts_for(&[1.0; 8], 1.0, 0.5, 4);
        assert_eq!(even, vec![2.0, 3.0, 4.0]);
        let crowded = cuts_for(&[10.0, 0.0, 0.0], 0.0, 1.0, 3);
        assert!(crowded.windows(2).all(|w| w[1] > w[0]), "{crowded:?}");
    }

    #[test]
    fn bins_cover_the_span_on_cells() {
        assert_eq!(bins(0.0, 0.95, 0.1), (10, 0.1));
        let (n, width) = bins(0.0, 1e4, 0.01);
        assert!(n <= MAX_BINS && (width / 0.01 - (width / 0.01).round()).abs() < 1e-9 && n as Real * width >= 1e4);
    }
}
