//! The particle pairs' contact histories, packed region by region.
//!
//! In a flowing powder one listed pair in twenty touches. With one record
//! per listed pair, the touching pairs' 88-byte records lay about 2 KiB
//! apart, and reading each was a cache and TLB miss of its own: the pair
//! loop's largest single wait. Here the pair list is cut into regions of
//! [`REGION`] consecutive pairs (one task of the pair stage each), and each
//! region keeps only the records of its pairs that have one, packed
//! together in pair order at the start of the region's span of the store.
//! A pair's bit in [`PairHistories::live`] is set when it has a record; a
//! pair without one has the fresh default history. Nothing is lost by
//! leaving a pair out: an inactive history is always the default one
//! (`evaluate` resets a contact that breaks and starts a contact that
//! forms from the default).
//!
//! The pair stage updates a region in place, in one upward pass over
//! its pairs that reads the records from the region's start and writes
//! the new ones from there too (see [`Cursor`]). Both are streams, which
//! the hardware prefetches; in a dense bed, where nearly every pair keeps
//! its record, each record is written back where it was read. Where more
//! contacts have formed than broken so far in the pass, a write would land
//! on a record not yet read: the new record is then held back in the
//! cursor until that record has been read. Only when more are held than
//! the cursor has room for do the records not yet read move to the
//! region's end, where they are read instead.
//!
//! A checkpoint holds one record per listed pair (the serialised form),
//! so it does not depend on this layout.

use crate::dem::buffers::reserve_total;
use crate::dem::contact::ContactHistory;
use crate::dem::contact::batch::LANES;
use crate::dem::dim::Vector;
use rayon::prelude::*;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::mem::MaybeUninit;
use std::ops::Range;

/// Pairs per region (a multiple of [`LANES`]; one task of the pair stage).
pub const REGION: usize = 32 * LANES;

/// Live words per region.
pub const REGION_WORDS: usize = REGION / LANES;

/// No pair or record.
const NONE: u32 = u32::MAX;

/// The histories of a pair list (see the module docs).
#[derive(Debug, Clone, Default)]
pub struct PairHistories<V: Vector> {
    /// Bit l of word c is set when pair `c * LANES + l` has a record.
    live: Vec<u32>,
    /// One place per listed pair; region r's records fill the first of
    /// places `span(r)`, the rest are unused.
    records: Vec<ContactHistory<V>>,
}

/// New records a [`Cursor`] can hold back (see there).
const HELD: usize = 32;

/// The read and write places of one region during the pair stage, as
/// offsets into the region's span of `len` places, `stored` of them
/// holding records. The pass reads the old records in order and places
/// the new ones in order from the start; it writes each some time after
/// its place was given, in any order (the kernel's lanes when their batch
/// is full, an adhesive pair's at once, ahead of them).
///
/// A write to a place whose old record is not yet read (more contacts
/// have formed than broken so far in the pass) is held back in the
/// cursor, and goes to its place once that place's record has been read:
/// when the cursor is full and at [`Cursor::finish`]. In a dense bed the
/// excess of formed over broken contacts within a region stays a few, so
/// the held records are few; moving every record not yet read out of the
/// way instead (a region's unread records, up to 90 KiB, each time one
/// contact formed early in a region) took 4 % of a 50,000-particle
/// settling bed's step.
///
/// If more than `HELD` (32) are held, the records not yet read move up by the
/// region's slack, `len − stored`, to the region's end, and the rest are
/// read from there. They are then safe until read: each record placed is
/// either an old one read or one of the `len − stored` pairs without, so
/// `placed ≤ read + len − stored` throughout, and every place given lies
/// below `read + len − stored`, where the unread records now start. The
/// held records then go to their places, all below that.
#[derive(Debug)]
pub struct Cursor<V: Vector> {
    read: usize,
    placed: usize,
    stored: usize,
    slack: usize,
    /// The records not yet read are at the region's end.
    moved: bool,
    /// Records held back (the first `held` of `holding`), with their
    /// places.
    held: usize,
    places: [u32; HELD],
    holding: [MaybeUninit<ContactHistory<V>>; HELD],
}

impl<V: Vector> Cursor<V> {
    /// The cursor of a region of `len` places, `stored` of them records.
    #[inline(always)]
    pub fn new(len: usize, stored: usize) -> Self {
        Cursor {
            read: 0,
            placed: 0,
            stored,
            slack: len - stored,
            moved: false,
            held: 0,
            places: [0; HELD],
            holding: [const { MaybeUninit::uninit() }; HELD],
        }
    }

    /// Where the next old record (in pair order) is.
    #[inline(always)]
    pub fn next_read(&mut self) -> usize {
        let r = self.read;
        self.read += 1;
        if self.moved { r + self.slack } else { r }
    }

    /// The place of the next new record (in pair order).
    #[inline(always)]
    pub fn next_place(&mut self) -> usize {
        self.placed += 1;
        self.placed - 1
    }

    /// The record for `place` (a place given, in any order), to be
    /// overwritten whole: in `records`, or held back if that place's old
    /// record is not yet read.
    #[inline(always)]
    pub fn write<'a>(
        &'a mut self,
        records: &'a mut [ContactHistory<V>],
        place: usize,
    ) -> &'a mut ContactHistory<V> {
        debug_assert!(place < self.placed);
        if !self.moved && place >= self.read && place < self.stored {
            return self.hold(records, place);
        }
        &mut records[place]
    }

    /// Hold back the record for `place`, making room first if need be.
    #[inline(never)]
    fn hold<'a>(
        &'a mut self,
        records: &'a mut [ContactHistory<V>],
        place: usize,
    ) -> &'a mut ContactHistory<V> {
        if self.held == HELD {
            self.release(records, self.read);
        }
        if self.held == HELD {
            records.copy_within(self.read..self.stored, self.read + self.slack);
            self.moved = true;
            self.release(records, usize::MAX);
            return &mut records[place];
        }
        let k = self.held;
        self.held += 1;
        self.places[k] = place as u32;
        self.holding[k].write(ContactHistory::default())
    }

    /// Write the held records whose places lie below `upto` to them (all
    /// of them read), keeping the others.
    fn release(&mut self, records: &mut [ContactHistory<V>], upto: usize) {
        let mut kept = 0;
        for k in 0..self.held {
            // SAFETY: the first `held` entries were written by `hold`.
            let h = unsafe { self.holding[k].assume_init_read() };
            let place = self.places[k] as usize;
            if place < upto {
                records[place] = h;
            } else {
                self.places[kept] = place as u32;
                self.holding[kept].write(h);
                kept += 1;
            }
        }
        self.held = kept;
    }

    /// Once every old record is read: the held records to their places.
    #[inline]
    pub fn finish(&mut self, records: &mut [ContactHistory<V>]) {
        debug_assert_eq!(self.read, self.stored, "every old record was read");
        if self.held > 0 {
            self.release(records, usize::MAX);
        }
    }

    /// Records read (all of them once the pass is over).
    #[cfg(test)]
    fn reads(&self) -> usize {
        self.read
    }

    /// Whether the records not yet read were moved to the region's end.
    #[cfg(test)]
    fn moved(&self) -> bool {
        self.moved
    }
}

/// The records a region's live words count.
#[inline]
pub fn stored(words: &[u32]) -> usize {
    words.iter().map(|w| w.count_ones() as usize).sum()
}

impl<V: Vector> PairHistories<V> {
    /// Histories for a list of `hist.len()` pairs, pair k's being `hist[k]`
    /// (inactive ones are the default and are not kept).
    pub fn from_aligned(hist: &[ContactHistory<V>]) -> Self {
        let mut h = PairHistories {
            live: vec![0; hist.len().div_ceil(LANES)],
            records: vec![ContactHistory::default(); hist.len()],
        };
        for (r, region) in hist.chunks(REGION).enumerate() {
            let kept = region.iter().enumerate().filter(|(_, rec)| rec.active);
            for (place, (l, rec)) in (r * REGION..).zip(kept) {
                let k = r * REGION + l;
                h.live[k / LANES] |= 1 << (k % LANES);
                h.records[place] = *rec;
            }
        }
        h
    }

    /// One history per listed pair, the default for a pair without a record.
    pub fn to_aligned(&self) -> Vec<ContactHistory<V>> {
        let mut v = vec![ContactHistory::default(); self.len()];
        for (k, h) in self.iter() {
            v[k] = *h;
        }
        v
    }

    /// Listed pairs.
    pub fn len(&self) -> usize {
        self.records.len()
    }

    pub fn is_empty(&self) -> bool {
        self.records.is_empty()
    }

    /// One word per [`LANES`] pairs: bit l of word c is set when pair
    /// `c * LANES + l` has a record (the pair stage also reads these as
    /// the pairs whose slots it wrote).
    pub fn live(&self) -> &[u32] {
        &self.live
    }

    /// Whether pair `k` has a record.
    pub fn is_live(&self, k: usize) -> bool {
        self.live[k / LANES] & (1 << (k % LANES)) != 0
    }

    /// Pairs that have a record.
    pub fn count(&self) -> usize {
        stored(&self.live)
    }

    /// For the pair stage: the live words and the records, to be updated
    /// region by region through a [`Cursor`].
    pub fn parts_mut(&mut self) -> (&mut [u32], &mut [ContactHistory<V>]) {
        (&mut self.live, &mut self.records)
    }

    fn regions(&self) -> usize {
        self.len().div_ceil(REGION)
    }

    /// Region r's pairs (and places).
    fn span(&self, r: usize) -> Range<usize> {
        r * REGION..((r + 1) * REGION).min(self.len())
    }

    /// The pairs that have a record, with it, in pair order.
    pub fn iter(&self) -> impl Iterator<Item = (usize, &ContactHistory<V>)> + '_ {
        (0..self.regions()).flat_map(move |r| {
            let first = r * REGION;
            self.span(r)
                .filter(move |&k| self.is_live(k))
                .zip(&self.records[first..])
        })
    }

    /// The histories of a rebuilt list of `new_len` pairs into `out`: each
    /// new pair gets the record of the old pair of the same key, if it had
    /// an active one. `old_key(k)` is old pair k's key and `new_key(m)` new
    /// pair m's, increasing with m (keys are unique). `targets` and
    /// `sources` are scratch. The result is the same for any thread count:
    /// each record has one place, found from the keys alone.
    pub fn carry_into(
        &self,
        old_key: impl Fn(usize) -> u64 + Sync,
        new_len: usize,
        new_key: impl Fn(usize) -> u64 + Sync,
        out: &mut Self,
        targets: &mut Vec<u32>,
        sources: &mut Vec<u32>,
    ) {
        // Each record's new pair: the old keys of a region rise nearly in
        // order, so each search starts from the last one's result.
        reserve_total(targets, self.len());
        targets.clear();
        targets.resize(self.len(), NONE);
        targets
            .par_chunks_mut(REGION)
            .enumerate()
            .for_each(|(r, targets)| {
                let base = r * REGION;
                let mut hint = 0;
                let live = self.span(r).filter(|&k| self.is_live(k));
                for (place, k) in (base..).zip(live) {
                    if self.records[place].active {
                        targets[place - base] = seek(new_len, old_key(k), &new_key, &mut hint);
                    }
                }
            });
        // Each new pair's record, by its place in the old store.
        reserve_total(sources, new_len);
        sources.clear();
        sources.resize(new_len, NONE);
        for (place, &m) in targets.iter().enumerate() {
            if m != NONE {
                sources[m as usize] = place as u32;
            }
        }
        reserve_total(&mut out.live, new_len.div_ceil(LANES));
        out.live.clear();
        out.live.resize(new_len.div_ceil(LANES), 0);
        // Only the places that get records are written (the rest are
        // never read).
        reserve_total(&mut out.records, new_len);
        out.records.resize(new_len, ContactHistory::default());
        out.records
            .par_chunks_mut(REGION)
            .zip(out.live.par_chunks_mut(REGION_WORDS))
            .zip(sources.par_chunks(REGION))
            .for_each(|((records, live), sources)| {
                let mut w = 0;
                for (l, &place) in sources.iter().enumerate() {
                    if place != NONE {
                        records[w] = self.records[place as usize];
                        live[l / LANES] |= 1 << (l % LANES);
                        w += 1;
                    }
                }
            });
    }
}

/// The m below `n` with `key(m) == k` (`key` increasing), or [`NONE`]:
/// a galloping search from `hint`, which is left at the first m with
/// `key(m) ≥ k`.
fn seek(n: usize, k: u64, key: &impl Fn(usize) -> u64, hint: &mut usize) -> u32 {
    let h = (*hint).min(n);
    let (mut lo, mut hi);
    if h < n && key(h) < k {
        // key(lo − 1) < k throughout; stop at hi = n or key(hi) ≥ k.
        lo = h + 1;
        let mut step = 1;
        loop {
            hi = (lo + step).min(n);
            if hi == n || key(hi) >= k {
                break;
            }
            lo = hi + 1;
            step *= 2;
        }
    } else {
        (lo, hi) = (0, h);
    }
    // The first m in lo..=hi with key(m) ≥ k (hi is one, or n).
    while lo < hi {
        let mid = lo + (hi - lo) / 2;
        if key(mid) < k {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    *hint = lo;
    if lo < n && key(lo) == k {
        lo as u32
    } else {
        NONE
    }
}

impl<V: Vector> Serialize for PairHistories<V> {
    /// As one history per listed pair, in pair order.
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut kept = self.iter().peekable();
        s.collect_seq(
            (0..self.len()).map(|k| match kept.next_if(|&(j, _)| j == k) {
                Some((_, h)) => *h,
                None => ContactHistory::default(),
            }),
        )
    }
}

impl<'de, V: Vector> Deserialize<'de> for PairHistories<V> {
    fn deserialize<De: Deserializer<'de>>(d: De) -> Result<Self, De::Error> {
        let hist = Vec::<ContactHistory<V>>::deserialize(d)?;
        Ok(Self::from_aligned(&hist))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    fn marked(f: f64) -> ContactHistory<DVec3> {
        ContactHistory {
            active: true,
            normal_force: f,
            ..Default::default()
        }
    }

    /// Some pairs of every few regions with a record, the last region short.
    fn sample(len: usize) -> Vec<ContactHistory<DVec3>> {
        (0..len)
            .map(|k| {
                if (k * 7919) % 13 < 3 {
                    marked(k as f64 + 1.0)
                } else {
                    ContactHistory::default()
                }
            })
            .collect()
    }

    /// The packed form gives back every pair's history, and serialises
    /// as one history per pair.
    #[test]
    fn packing_round_trips() {
        let aligned = sample(3 * REGION + 100);
        let h = PairHistories::from_aligned(&aligned);
        assert_eq!(h.count(), aligned.iter().filter(|a| a.active).count());
        assert_eq!(h.to_aligned(), aligned);
        let text = serde_json::to_string(&h).unwrap();
        assert_eq!(text, serde_json::to_string(&aligned).unwrap());
        let read: PairHistories<DVec3> = serde_json::from_str(&text).unwrap();
        assert_eq!(read.to_aligned(), aligned);
    }

    /// A region updated through a cursor, with pairs gaining and losing
    /// their records at random and the writes a few places behind the
    /// reads (as the kernel's lanes are written), or right behind them,
    /// in the order of their places or in any order (as an adhesive
    /// pair's write goes ahead of the batch's):
    /// each pair reads its own old record, and the new records are packed
    /// at the start in pair order. A write that landed on a record not
    /// yet read would show as a wrong record read.
    #[test]
    fn cursor_updates_a_region_in_place() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            state >> 33
        };
        let (mut moved, mut held) = (0, 0);
        let cases = [
            (REGION, 50, 50, 0),
            (REGION, 50, 50, 32),
            (300, 95, 95, 7),
            (300, 5, 95, 0),
            (300, 5, 95, 32),
            (REGION, 100, 100, 32),
            (REGION, 0, 100, 3),
            (REGION, 30, 100, 1),
            (REGION, 70, 100, 32),
        ];
        let runs = [false, true]
            .into_iter()
            .flat_map(|s| cases.map(|c| (s, c)));
        for (shuffled, (len, share_old, share_new, lag)) in runs {
            let old: Vec<bool> = (0..len).map(|_| next() % 100 < share_old).collect();
            let new: Vec<bool> = (0..len).map(|_| next() % 100 < share_new).collect();
            let n_old = old.iter().filter(|&&b| b).count();
            let mut rec = vec![marked(-1.0); len];
            for (w, k) in (0..len).filter(|&k| old[k]).enumerate() {
                rec[w] = marked(k as f64);
            }
            let mut c = Cursor::new(len, n_old);
            let mut pending = std::collections::VecDeque::new();
            for k in 0..len {
                if old[k] {
                    let r = c.next_read();
                    moved += usize::from(r != c.reads() - 1);
                    assert_eq!(rec[r].normal_force, k as f64, "pair {k} read its own");
                }
                if new[k] {
                    pending.push_back((c.next_place(), k));
                }
                while pending.len() > lag {
                    let at = if shuffled {
                        next() as usize % pending.len()
                    } else {
                        0
                    };
                    let (place, k) = pending.remove(at).unwrap();
                    held += usize::from(!c.moved() && place >= c.reads() && place < n_old);
                    *c.write(&mut rec, place) = marked(1e6 + k as f64);
                }
            }
            while !pending.is_empty() {
                let at = if shuffled {
                    next() as usize % pending.len()
                } else {
                    0
                };
                let (place, k) = pending.remove(at).unwrap();
                held += usize::from(!c.moved() && place >= c.reads() && place < n_old);
                *c.write(&mut rec, place) = marked(1e6 + k as f64);
            }
            assert_eq!(c.reads(), n_old);
            c.finish(&mut rec);
            let n_new = new.iter().filter(|&&b| b).count();
            let got: Vec<f64> = rec[..n_new].iter().map(|h| h.normal_force).collect();
            let want: Vec<f64> = (0..len)
                .filter(|&k| new[k])
                .map(|k| 1e6 + k as f64)
                .collect();
            assert_eq!(got, want, "len {len}, lag {lag}, shuffled {shuffled}");
        }
        // Both ways of keeping an unread record: the new one held back,
        // and (past the cursor's room) the unread ones moved.
        assert!(held > 50, "writes held back: {held}");
        assert!(moved > 50, "records read from the tail: {moved}");
    }

    /// A rebuild's carry: each new pair gets the active record of the old
    /// pair of its key; records of pairs gone, and inactive ones, are
    /// dropped.
    #[test]
    fn carry_follows_keys() {
        let n_old = 2 * REGION + 37;
        let mut aligned = sample(n_old);
        // Old pair k has key 3k, except a few swapped (keys out of order).
        let old_key = |k: usize| {
            let k = if k % 97 == 5 {
                k + 1
            } else if k % 97 == 6 {
                k - 1
            } else {
                k
            };
            3 * k as u64
        };
        let mut h = PairHistories::from_aligned(&aligned);
        // One stored record made inactive (a contact that just broke).
        let broken = h.iter().nth(10).unwrap().0;
        h.records[10].active = false;
        aligned[broken] = ContactHistory::default();
        // New keys: every even multiple of 3 and some new ones in between.
        let new_keys: Vec<u64> = (0..3 * n_old as u64 + 10)
            .filter(|k| k % 6 == 0 || k % 10 == 1)
            .collect();
        // Stale records in the output, to be overwritten or passed over.
        let mut out = PairHistories::from_aligned(&sample(5000));
        let (mut t, mut s) = (vec![], vec![]);
        h.carry_into(
            old_key,
            new_keys.len(),
            |m| new_keys[m],
            &mut out,
            &mut t,
            &mut s,
        );
        let by_key: std::collections::HashMap<u64, ContactHistory<DVec3>> =
            (0..n_old).map(|k| (old_key(k), aligned[k])).collect();
        let got = out.to_aligned();
        let mut carried = 0;
        for (m, &key) in new_keys.iter().enumerate() {
            let want = by_key.get(&key).copied().unwrap_or_default();
            assert_eq!(got[m], want, "new pair {m}, key {key}");
            carried += usize::from(want.active);
        }
        assert!(carried > 100, "{carried}");
        assert_eq!(out.count(), carried);
    }

    /// The galloping search finds every present key from any hint, and
    /// none of the absent ones.
    #[test]
    fn seek_finds_keys_from_any_hint() {
        let keys: Vec<u64> = (0..500).map(|k| 2 * k * k + 1).collect();
        let key = |m: usize| keys[m];
        for hint0 in [0, 1, 7, 250, 499, 500, 10_000] {
            for (m, &k) in keys.iter().enumerate() {
                let mut hint = hint0;
                assert_eq!(seek(keys.len(), k, &key, &mut hint), m as u32);
                let mut hint = hint0;
                assert_eq!(seek(keys.len(), k + 1, &key, &mut hint), NONE);
            }
            let mut hint = hint0;
            assert_eq!(seek(keys.len(), 0, &key, &mut hint), NONE);
            assert_eq!(seek(0, 5, &key, &mut hint), NONE);
        }
    }
}
