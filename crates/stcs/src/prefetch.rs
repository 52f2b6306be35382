//! Software prefetching for the loops that visit a full population.
//!
//! \[M\] formation and the prediction array read every member of a set,
//! and each member's memory leads to more memory (a network's buffer, the
//! prediction weights) that is an allocation of its own, made when the
//! classifier was born. In a full population little of that is still in a
//! cache, and the hardware prefetcher cannot guess where the next
//! allocation lies. [`Ahead`] reads a loop's indices some way ahead of
//! their use, so that the loop can ask for each item's memory in two
//! stages before its turn: the item itself first, then what it points to.
//! A prefetch is a hint only: it changes no result.

/// How many indices ahead of the one in use [`Ahead`] reads: far enough
/// that the memory has arrived by the time it is needed, near enough that
/// it is still in the first-level cache.
const AHEAD: usize = 16;

/// The fewest items a slice (the population) should hold for a loop over
/// it, or over a set of its members, to prefetch ([`with_prefetch`]). It
/// counts macroclassifiers, the length of the population's vector, not N.
/// Below it the hints only cost instructions and queue slots: \[M\] at
/// N = 1000 was 5–10 % slower with them (docs/PERFORMANCE.md, follow-up
/// 9), and so were the presets' grid populations of 4000–5000
/// macroclassifiers, where a resumed Spiking TCS run took 5–8 % and an MLP
/// TCS run 10–13 % longer with them; on the \[M\] bench with 5–9 hidden
/// neurons they start to pay between 5000 and 6000 networks (follow-up
/// 12). Full populations of 12000 to 20000 gain (follow-up 9).
pub(crate) const MIN_ITEMS: usize = 6144;

/// `$body` with the constant `$P` set to whether a loop over a
/// population of `$len` items should prefetch (at least [`MIN_ITEMS`]):
/// the loop is compiled both ways and the choice made once per call.
macro_rules! with_prefetch {
    ($len:expr, $P:ident => $body:expr) => {
        if $len >= $crate::prefetch::MIN_ITEMS {
            const $P: bool = true;
            $body
        } else {
            const $P: bool = false;
            $body
        }
    };
}
pub(crate) use with_prefetch;

/// Asks the CPU to start loading `items`' memory into its first-level
/// cache, and returns at once.
#[inline(always)]
pub(crate) fn prefetch<T>(items: &[T]) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        if items.is_empty() {
            return;
        }
        // One hint per cache line that `items` touches, from the line its
        // first byte lies on.
        let start = items.as_ptr().cast::<i8>();
        let misalign = start as usize % 64;
        let line0 = start.wrapping_sub(misalign);
        for offset in (0..misalign + std::mem::size_of_val(items)).step_by(64) {
            // SAFETY: a prefetch never faults and changes nothing the
            // program can observe; the address lies on a line of `items`.
            #[allow(unsafe_code)]
            unsafe {
                _mm_prefetch::<_MM_HINT_T0>(line0.wrapping_add(offset))
            };
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = items;
}

/// [`prefetch`] for the line that holds `x`: for the fields a loop reads
/// out of a large struct, rather than all its lines.
#[inline(always)]
pub(crate) fn prefetch_ref<T>(x: &T) {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
        // SAFETY: as in `prefetch`.
        #[allow(unsafe_code)]
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(std::ptr::from_ref(x).cast())
        };
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = x;
}

/// The two times [`Ahead::next`] names an index before its turn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Stage {
    /// As it is read, [`AHEAD`] - 1 turns ahead (fewer at the start): time
    /// to ask for the item's own memory.
    Far,
    /// As it comes within [`AHEAD`] / 2 turns: time to ask for the memory
    /// the item points to.
    Near,
}

/// The indices of an iterator, in their order, read up to [`AHEAD`] ahead
/// of their use. [`next`](Ahead::next) names each index twice before it
/// returns it, at each [`Stage`]. Off (`ON = false`) it names nothing and
/// is the iterator itself: the loops that use it are compiled both ways
/// ([`with_prefetch`]), since even an untaken branch per item slowed \[M\]
/// at N = 1000.
pub(crate) struct Ahead<I, const ON: bool> {
    it: I,
    ring: [usize; AHEAD],
    head: usize,
    len: usize,
    /// Whether the iterator has ended.
    ended: bool,
    /// How many indices at the front were named the second time.
    near: usize,
}

impl<I: Iterator<Item = usize>, const ON: bool> Ahead<I, ON> {
    /// The window over `it`, empty.
    pub(crate) fn new(it: I) -> Self {
        Ahead {
            it,
            ring: [0; AHEAD],
            head: 0,
            len: 0,
            ended: false,
            near: 0,
        }
    }

    /// The next index of the iterator. On the way it calls `name` with
    /// each index it reads ([`Stage::Far`]) and each index that comes
    /// within [`AHEAD`] / 2 of its turn ([`Stage::Near`]), the returned one
    /// included if it was not named so before.
    pub(crate) fn next(&mut self, mut name: impl FnMut(usize, Stage)) -> Option<usize> {
        if !ON {
            return self.it.next();
        }
        while self.len < AHEAD && !self.ended {
            match self.it.next() {
                Some(j) => {
                    self.ring[(self.head + self.len) % AHEAD] = j;
                    self.len += 1;
                    name(j, Stage::Far);
                }
                None => self.ended = true,
            }
        }
        while self.near < self.len.min(AHEAD / 2 + 1) {
            name(self.ring[(self.head + self.near) % AHEAD], Stage::Near);
            self.near += 1;
        }
        if self.len == 0 {
            return None;
        }
        let i = self.ring[self.head];
        self.head = (self.head + 1) % AHEAD;
        self.len -= 1;
        self.near -= 1;
        Some(i)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every index comes out once, in order, and is named at each stage
    /// once before it comes out, whatever the length.
    #[test]
    fn every_index_in_order_named_twice_before_its_turn() {
        for n in [0, 1, 7, 8, 9, 16, 17, 100] {
            let it = (0..n).map(|k| k * 3 + 1);
            let mut ahead = Ahead::<_, true>::new(it);
            let (mut far, mut near, mut out) = (Vec::new(), Vec::new(), Vec::new());
            while let Some(i) = ahead.next(|j, stage| match stage {
                Stage::Far => far.push(j),
                Stage::Near => near.push(j),
            }) {
                assert!(far.contains(&i) && near.contains(&i), "{i} of {n}");
                out.push(i);
            }
            let want: Vec<usize> = (0..n).map(|k| k * 3 + 1).collect();
            assert_eq!(out, want);
            assert_eq!(far, want);
            assert_eq!(near, want);
        }
    }

    /// Once the window is full, an index is named far `AHEAD - 1` turns
    /// and near `AHEAD / 2` turns before the turn it comes out.
    #[test]
    fn names_come_ahead_of_use() {
        let mut ahead = Ahead::<_, true>::new(0..100);
        let mut when_far = vec![usize::MAX; 100];
        let mut when_near = vec![usize::MAX; 100];
        let mut turn = 0;
        while let Some(i) = ahead.next(|j, stage| match stage {
            Stage::Far => when_far[j] = turn,
            Stage::Near => when_near[j] = turn,
        }) {
            if i >= AHEAD {
                assert_eq!(turn - when_far[i], AHEAD - 1, "far, {i}");
            }
            if i > AHEAD / 2 {
                assert_eq!(turn - when_near[i], AHEAD / 2, "near, {i}");
            }
            turn += 1;
        }
    }

    /// Off, the indices pass through unnamed.
    #[test]
    fn off_names_nothing() {
        let mut ahead = Ahead::<_, false>::new(0..20);
        let mut out = Vec::new();
        while let Some(i) = ahead.next(|j, _| panic!("named {j}")) {
            out.push(i);
        }
        assert_eq!(out, (0..20).collect::<Vec<_>>());
    }

    #[test]
    fn prefetch_takes_any_slice() {
        prefetch::<f64>(&[]);
        prefetch(&[1.0f64; 33][3..]);
        prefetch(std::slice::from_ref(&(1u8, 2u64)));
        prefetch_ref(&[0u8; 300]);
    }
}
