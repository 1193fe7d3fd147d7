//! Input checks, the pivot pairing, the fill-reducing ordering and the symbolic factorisation.

use crate::LdlError;

/// Marks "no node" in the elimination tree and "unpaired" nowhere else.
pub(crate) const NONE: u32 = u32::MAX;

/// Checks a triplet pattern (0-based indices) against the dimension.
pub(crate) fn check_pattern(n: usize, rows: &[u32], cols: &[u32]) -> Result<(), LdlError> {
    if n >= NONE as usize / 2 {
        return Err(LdlError::TooLarge { n });
    }
    if rows.len() != cols.len() {
        return Err(LdlError::LengthMismatch {
            what: "column indices",
            expected: rows.len(),
            got: cols.len(),
        });
    }
    for (entry, (&r, &c)) in rows.iter().zip(cols).enumerate() {
        if r as usize >= n || c as usize >= n {
            return Err(LdlError::IndexOutOfRange {
                entry,
                row: r as usize,
                col: c as usize,
                n,
            });
        }
    }
    Ok(())
}

/// Checks the values of a triplet matrix: as many as entries, all finite.
pub(crate) fn check_values(rows: &[u32], cols: &[u32], values: &[f64]) -> Result<(), LdlError> {
    if values.len() != rows.len() {
        return Err(LdlError::LengthMismatch {
            what: "values",
            expected: rows.len(),
            got: values.len(),
        });
    }
    if let Some(entry) = values.iter().position(|v| !v.is_finite()) {
        return Err(LdlError::NotFinite {
            entry,
            row: rows[entry] as usize,
            col: cols[entry] as usize,
        });
    }
    Ok(())
}

/// Checks a partner array: `partner[i] == i` (1×1 pivot) or a symmetric pairing `i <-> j`.
pub(crate) fn check_partner(n: usize, partner: &[u32]) -> Result<(), LdlError> {
    if partner.len() != n {
        return Err(LdlError::LengthMismatch {
            what: "partner array",
            expected: n,
            got: partner.len(),
        });
    }
    for (i, &j) in partner.iter().enumerate() {
        if j as usize >= n || partner[j as usize] as usize != i {
            return Err(LdlError::BadPairing { row: i });
        }
    }
    Ok(())
}

/// Ruiz's symmetric ∞-norm equilibration on triplets (duplicates counted separately, which is
/// good enough for choosing pivots): the scaled values `s_r v s_c`.
fn equilibrated(n: usize, rows: &[u32], cols: &[u32], values: &[f64]) -> Vec<f64> {
    let mut s = vec![1.0f64; n];
    let mut rmax = vec![0.0f64; n];
    let mut scaled = values.to_vec();
    for _ in 0..3 {
        rmax.fill(0.0);
        for ((&r, &c), &v) in rows.iter().zip(cols).zip(&scaled) {
            rmax[r as usize] = rmax[r as usize].max(v.abs());
            rmax[c as usize] = rmax[c as usize].max(v.abs());
        }
        for (si, m) in s.iter_mut().zip(&rmax) {
            if *m > 0.0 {
                *si /= m.sqrt();
            }
        }
        for (((&r, &c), &v), out) in rows.iter().zip(cols).zip(values).zip(scaled.iter_mut()) {
            *out = s[r as usize] * v * s[c as usize];
        }
    }
    scaled
}

/// Per row (of the equilibrated matrix, as the callers pass it): the summed diagonal value and the largest off-diagonal
/// magnitude of the triplets.
fn row_scales(n: usize, rows: &[u32], cols: &[u32], values: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let mut diag = vec![0.0; n];
    let mut offmax = vec![0.0f64; n];
    for ((&r, &c), &v) in rows.iter().zip(cols).zip(values) {
        if r == c {
            diag[r as usize] += v;
        } else {
            offmax[r as usize] = offmax[r as usize].max(v.abs());
            offmax[c as usize] = offmax[c as usize].max(v.abs());
        }
    }
    (diag, offmax)
}

/// Whether row `i` counts as having a zero diagonal.
fn zero_diag(diag: &[f64], offmax: &[f64], i: usize, tol: f64) -> bool {
    diag[i].abs() <= tol * offmax[i]
}

/// Value-based pairing (see the crate docs): rows whose diagonal is at most `tol` times their
/// largest off-diagonal magnitude are matched, largest `|a_ij|` first, with an unpaired neighbour.
pub(crate) fn pair_by_value(
    n: usize,
    rows: &[u32],
    cols: &[u32],
    values: &[f64],
    tol: f64,
) -> Vec<u32> {
    let scaled = equilibrated(n, rows, cols, values);
    let (diag, offmax) = row_scales(n, rows, cols, &scaled);
    greedy(n, rows, cols, &scaled, |i| {
        zero_diag(&diag, &offmax, i, tol)
    })
}

fn greedy(
    n: usize,
    rows: &[u32],
    cols: &[u32],
    values: &[f64],
    is_zero: impl Fn(usize) -> bool,
) -> Vec<u32> {
    let mut edges: Vec<(f64, u32, u32)> = rows
        .iter()
        .zip(cols)
        .zip(values)
        .filter(|((&r, &c), &v)| r != c && v != 0.0 && (is_zero(r as usize) || is_zero(c as usize)))
        .map(|((&r, &c), &v)| (v.abs(), r, c))
        .collect();
    // Largest magnitude first; ties by index so the result is deterministic.
    edges.sort_unstable_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut partner: Vec<u32> = (0..n as u32).collect();
    for &(_, r, c) in &edges {
        let (ri, ci) = (r as usize, c as usize);
        if partner[ri] == r && partner[ci] == c {
            partner[ri] = c;
            partner[ci] = r;
        }
    }
    // Greedy can leave a zero-diagonal row whose neighbours were all taken (two constraints
    // competing for one variable); augmenting paths re-route earlier pairs to cover it.
    let zero: Vec<bool> = (0..n).map(&is_zero).collect();
    if (0..n).any(|i| zero[i] && partner[i] as usize == i) {
        let mut cnt = vec![0usize; n + 1];
        for &(_, r, c) in &edges {
            cnt[r as usize + 1] += 1;
            cnt[c as usize + 1] += 1;
        }
        for i in 0..n {
            cnt[i + 1] += cnt[i];
        }
        let mut next = cnt.clone();
        let mut adj = vec![0u32; cnt[n]];
        // `edges` is sorted by magnitude: neighbours are tried largest coupling first.
        for &(_, r, c) in &edges {
            adj[next[r as usize]] = c;
            next[r as usize] += 1;
            adj[next[c as usize]] = r;
            next[c as usize] += 1;
        }
        let mut visited = vec![u32::MAX; n];
        for z in 0..n {
            if zero[z] && partner[z] as usize == z {
                augment(
                    z,
                    z as u32,
                    &cnt,
                    &adj,
                    &zero,
                    &mut partner,
                    &mut visited,
                    0,
                );
            }
        }
    }
    partner
}

/// Depth-first augmenting path from the unpaired zero-diagonal row `z` (`stamp` marks this
/// search); a row keeps a partner unless it needs none (nonzero diagonal).
#[allow(clippy::too_many_arguments)]
fn augment(
    z: usize,
    stamp: u32,
    cnt: &[usize],
    adj: &[u32],
    zero: &[bool],
    partner: &mut [u32],
    visited: &mut [u32],
    depth: usize,
) -> bool {
    // Bounded depth: a long re-routing chain is not worth it (the row then stays 1x1).
    if depth > 64 {
        return false;
    }
    visited[z] = stamp;
    for &v in &adj[cnt[z]..cnt[z + 1]] {
        let vi = v as usize;
        if vi == z || visited[vi] == stamp {
            continue;
        }
        visited[vi] = stamp;
        let w = partner[vi] as usize;
        if w == vi {
            partner[z] = v;
            partner[vi] = z as u32;
            return true;
        }
        if !zero[w] || (w != z && augment(w, stamp, cnt, adj, zero, partner, visited, depth + 1)) {
            // `w` needs no partner, or found another one: `v` is free for `z`.
            if partner[w] as usize == vi {
                partner[w] = w as u32;
            }
            partner[z] = v;
            partner[vi] = z as u32;
            return true;
        }
    }
    false
}

/// The ordering and the symbolic factorisation of one pattern with one pairing.
#[derive(Clone, Debug)]
pub(crate) struct Symbolic {
    pub n: usize,
    /// New position `k` holds original row `perm[k]`.
    pub perm: Vec<u32>,
    /// Pivot kind per position: 1 = 1×1, 2 = first of a 2×2, 0 = second of a 2×2.
    pub bsize: Vec<u32>,
    /// The permuted matrix, upper triangle incl. diagonal, CSC, duplicates merged.
    pub ap: Vec<u32>,
    pub ai: Vec<u32>,
    /// Triplet `t` is added into `ax[map[t]]`.
    pub map: Vec<u32>,
    /// Block elimination tree over pivot leads (`NONE` = root).
    pub parent: Vec<u32>,
    /// Column pointers of L.
    pub lp: Vec<u32>,
    /// The partner array the ordering was made for.
    pub partner: Vec<u32>,
}

impl Symbolic {
    /// AMD on the graph with pairs compressed to one node, then [`Symbolic::with_order`].
    pub fn analyse(
        n: usize,
        rows: &[u32],
        cols: &[u32],
        partner: &[u32],
    ) -> Result<Self, LdlError> {
        let perm = amd_order(n, rows, cols, partner)?;
        Self::with_order(n, rows, cols, &perm, partner)
    }

    /// The symbolic factorisation for a given order; the members of a pair must be adjacent.
    pub fn with_order(
        n: usize,
        rows: &[u32],
        cols: &[u32],
        perm: &[u32],
        partner: &[u32],
    ) -> Result<Self, LdlError> {
        check_pattern(n, rows, cols)?;
        check_partner(n, partner)?;
        if perm.len() != n {
            return Err(LdlError::LengthMismatch {
                what: "permutation",
                expected: n,
                got: perm.len(),
            });
        }
        let mut iperm = vec![NONE; n];
        for (k, &i) in perm.iter().enumerate() {
            if i as usize >= n || iperm[i as usize] != NONE {
                return Err(LdlError::BadPermutation { position: k });
            }
            iperm[i as usize] = k as u32;
        }
        let mut bsize = vec![1u32; n];
        let mut k = 0;
        while k < n {
            let i = perm[k];
            let j = partner[i as usize];
            if j != i {
                if k + 1 >= n || perm[k + 1] != j {
                    return Err(LdlError::BadPermutation { position: k });
                }
                bsize[k] = 2;
                bsize[k + 1] = 0;
                k += 2;
            } else {
                k += 1;
            }
        }

        // Permuted upper triangle, duplicates (and (i,j)/(j,i) twins) merged.
        let nz = rows.len();
        let mut cnt = vec![0u32; n + 1];
        let upper = |t: usize| -> (u32, u32) {
            let (a, b) = (iperm[rows[t] as usize], iperm[cols[t] as usize]);
            (a.min(b), a.max(b))
        };
        for t in 0..nz {
            cnt[upper(t).1 as usize + 1] += 1;
        }
        for c in 0..n {
            cnt[c + 1] += cnt[c];
        }
        let mut next = cnt.clone();
        let mut tmp_t = vec![0u32; nz];
        for t in 0..nz {
            let c = upper(t).1 as usize;
            tmp_t[next[c] as usize] = t as u32;
            next[c] += 1;
        }
        let mut ap = vec![0u32; n + 1];
        let mut ai = Vec::with_capacity(nz);
        let mut map = vec![0u32; nz];
        let mut last = vec![NONE; n]; // position of row r in the current column
        for c in 0..n {
            let start = ai.len() as u32;
            for q in cnt[c]..cnt[c + 1] {
                let t = tmp_t[q as usize] as usize;
                let r = upper(t).0 as usize;
                if last[r] != NONE && last[r] >= start {
                    map[t] = last[r];
                } else {
                    last[r] = ai.len() as u32;
                    map[t] = ai.len() as u32;
                    ai.push(r as u32);
                }
            }
            ap[c + 1] = ai.len() as u32;
        }

        // Block elimination tree and column counts (QDLDL's etree, on pivot blocks).
        let lead = |i: usize| if bsize[i] == 0 { i - 1 } else { i };
        let mut parent = vec![NONE; n];
        let mut mark = vec![NONE; n];
        let mut count = vec![0u32; n];
        for kk in 0..n {
            if bsize[kk] == 0 {
                continue;
            }
            let s = bsize[kk] as usize;
            mark[kk] = kk as u32;
            for col in kk..kk + s {
                for p in ap[col]..ap[col + 1] {
                    let i = ai[p as usize] as usize;
                    if i >= kk {
                        continue;
                    }
                    let mut jn = lead(i);
                    while mark[jn] != kk as u32 {
                        if parent[jn] == NONE {
                            parent[jn] = kk as u32;
                        }
                        count[jn] += s as u32;
                        mark[jn] = kk as u32;
                        jn = parent[jn] as usize;
                    }
                }
            }
        }
        let mut lp = vec![0u32; n + 1];
        let mut total: u64 = 0;
        for j in 0..n {
            let c = count[lead(j)];
            total += u64::from(c);
            if total >= u64::from(NONE) {
                return Err(LdlError::TooLarge { n });
            }
            lp[j + 1] = lp[j] + c;
        }
        Ok(Symbolic {
            n,
            perm: perm.to_vec(),
            bsize,
            ap,
            ai,
            map,
            parent,
            lp,
            partner: partner.to_vec(),
        })
    }

    /// Entries of L below the (block) diagonal.
    pub fn nnz_l(&self) -> usize {
        self.lp[self.n] as usize
    }
}

/// AMD on the compressed graph (a pair is one node), expanded to positions with each pair's
/// members adjacent.
pub(crate) fn amd_order(
    n: usize,
    rows: &[u32],
    cols: &[u32],
    partner: &[u32],
) -> Result<Vec<u32>, LdlError> {
    check_pattern(n, rows, cols)?;
    check_partner(n, partner)?;
    // Node ids in order of their smaller member.
    let mut node = vec![NONE; n];
    let mut members: Vec<(u32, u32)> = Vec::with_capacity(n);
    for i in 0..n {
        if node[i] != NONE {
            continue;
        }
        let j = partner[i] as usize;
        node[i] = members.len() as u32;
        node[j] = members.len() as u32;
        members.push((i as u32, j as u32));
    }
    let nb = members.len();
    if nb == 0 {
        return Ok(Vec::new());
    }
    // Full symmetric node adjacency (both directions), diagonal left out.
    let mut cnt = vec![0usize; nb + 1];
    for (&r, &c) in rows.iter().zip(cols) {
        let (a, b) = (node[r as usize] as usize, node[c as usize] as usize);
        if a != b {
            cnt[a + 1] += 1;
            cnt[b + 1] += 1;
        }
    }
    for k in 0..nb {
        cnt[k + 1] += cnt[k];
    }
    let mut next = cnt.clone();
    let mut adj = vec![0usize; cnt[nb]];
    for (&r, &c) in rows.iter().zip(cols) {
        let (a, b) = (node[r as usize] as usize, node[c as usize] as usize);
        if a != b {
            adj[next[b]] = a;
            next[b] += 1;
            adj[next[a]] = b;
            next[a] += 1;
        }
    }
    let (p, _pinv, _info) = amd::order(nb, &cnt, &adj, &amd::Control::default())
        .map_err(|s| LdlError::Ordering(format!("{s:?}")))?;
    let mut perm = Vec::with_capacity(n);
    for &b in &p {
        let (i, j) = members[b];
        perm.push(i);
        if j != i {
            perm.push(j);
        }
    }
    Ok(perm)
}
