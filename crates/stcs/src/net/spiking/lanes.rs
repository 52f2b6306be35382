//! Several spiking networks evaluated together: match-set formation's
//! kernel.
//!
//! One network's `activate` is a chain of dependent floating-point steps,
//! and a scalar kernel issues one operation of that chain at a time. Here
//! [`LANES`] networks with the same hidden layer size run in lock step:
//! every potential, current and spike mask is an array with one lane per
//! network, so each operation is written once for all lanes and the
//! compiler turns it into vector instructions.
//!
//! Every lane adds the same terms as `Spiking::run_fixed`, in the same
//! order (inputs ascending, then hidden neurons ascending, from `+0.0`), and
//! updates each neuron with [`Lif::step_lanes`], which gives the same bits
//! as the scalar `Lif::step`; so each network's outputs and new state are
//! bit for bit those of [`Network::activate`]. Two or three networks left
//! in a queue that never filled run as a batch whose other lanes idle
//! ([`part`]). A network left alone in its queue, those with more than
//! [`MAX_HIDDEN`] hidden neurons, tasks with more than [`MAX_INPUTS`]
//! inputs, and a threshold or reset value of `-0.0` take `activate`
//! itself. Without persistent state
//! (`NetParams::persist_state`) every network is reset before it is
//! queued, as `activate` resets it.
//!
//! There are two kernels: [`run`], portable Rust that the compiler
//! vectorises for the x86-64 baseline (SSE2, two lanes per register), and
//! on x86-64 a copy written with AVX2 intrinsics (module `avx2`), one
//! 256-bit register per lane array. The AVX2 copy runs where the CPU has it
//! ([`Isa::detect`]). Both do the same IEEE operations on the same terms in
//! the same order (Rust never fuses a multiply and an add; the one
//! rearrangement in `avx2` is exact, see there), so their results are bit
//! for bit the same; a unit test checks it.

use super::{activation, gate, Layout, Lif, Parts, Spiking, OUTPUTS};
use crate::net::{Activation, InputCoding, NetParams, Network};
use crate::prefetch::{prefetch, prefetch_ref, with_prefetch, Ahead, Stage};

/// Networks per kernel call.
pub(super) const LANES: usize = 4;

/// Largest hidden layer the lane kernels handle.
pub(super) const MAX_HIDDEN: usize = super::MAX_FIXED;

/// Most inputs the lane kernels handle.
pub(super) const MAX_INPUTS: usize = 8;

/// One `f64` per lane.
type Lane = [f64; LANES];

/// One spike mask per lane (all ones = spiked).
type Mask = [u64; LANES];

/// The instruction set a batch runs with.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Isa {
    /// The target's baseline (SSE2 on x86-64).
    Portable,
    /// AVX2, on an x86-64 CPU that has it.
    #[cfg(target_arch = "x86_64")]
    Avx2,
}

impl Isa {
    /// The best kernel this CPU runs (the check is cached by `std`).
    fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Isa::Avx2;
        }
        Isa::Portable
    }
}

/// See [`Network::activate_all`] and [`Network::activate_set`]: the items
/// `which` picks out of `items` are queued by the hidden layer size of
/// their network, and each full queue of [`LANES`] runs as one batch. What
/// is left at the end runs one network at a time. An index that `which`
/// repeats is activated once per occurrence, as by `activate`.
pub(super) fn activate_some<T>(
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Spiking,
    done: impl FnMut(&mut T, Activation),
) {
    activate_some_with(Isa::detect(), items, which, input, params, net, done);
}

/// [`activate_some`] with the kernels compiled for `isa`.
fn activate_some_with<T>(
    isa: Isa,
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Spiking,
    done: impl FnMut(&mut T, Activation),
) {
    with_prefetch!(items.len(), P => queue_and_run::<T, P>(isa, items, which, input, params, net, done));
}

/// [`activate_some_with`], prefetching each item's memory before its turn
/// if `PREFETCH` (see [`crate::prefetch`]).
fn queue_and_run<T, const PREFETCH: bool>(
    isa: Isa,
    items: &mut [T],
    which: impl Iterator<Item = usize>,
    input: &[f64],
    params: &NetParams,
    net: impl Fn(&mut T) -> &mut Spiking,
    mut done: impl FnMut(&mut T, Activation),
) {
    let one = |item: &mut T, done: &mut _| single(item, input, params, &net, done);
    let negative_zero = |x: f64| x.to_bits() == (-0.0f64).to_bits();
    if input.len() > MAX_INPUTS
        || negative_zero(params.lif_threshold)
        || negative_zero(params.lif_c)
    {
        which.for_each(|i| one(&mut items[i], &mut done));
        return;
    }
    let kernel = Kernel {
        isa,
        input,
        lif: Lif::new(params),
        steps: params.network_steps,
        currents: params.input_coding == InputCoding::Currents,
    };
    let high = params.high_spikes as u64;
    let mut queues = [[0usize; LANES]; MAX_HIDDEN];
    let mut lens = [0usize; MAX_HIDDEN];
    // Each network's sizes and buffer address, then its buffer, are asked
    // for some items before its turn.
    let mut which = Ahead::<_, PREFETCH>::new(which);
    while let Some(i) = which.next(|j, stage| match stage {
        Stage::Far => {
            // The fields read here, not the whole item.
            let n = net(&mut items[j]);
            prefetch_ref(&n.h);
            prefetch_ref(&n.buf);
        }
        Stage::Near => prefetch(&net(&mut items[j]).buf),
    }) {
        let n = net(&mut items[i]);
        if !params.persist_state {
            // As `activate` does: every activation starts from rest.
            n.reset();
        }
        let h = n.h;
        if h == 0 || h > MAX_HIDDEN || n.n_out != OUTPUTS || n.n_in != input.len() {
            one(&mut items[i], &mut done);
            continue;
        }
        let q = h - 1;
        queues[q][lens[q]] = i;
        lens[q] += 1;
        if lens[q] < LANES {
            continue;
        }
        lens[q] = 0;
        let Ok(mut batch) = items.get_disjoint_mut(queues[q]) else {
            // A repeated index: one at a time, in order.
            queues[q]
                .iter()
                .for_each(|&i| one(&mut items[i], &mut done));
            continue;
        };
        let counts = kernel.run(h, batch.each_mut().map(|item| &mut *net(item).buf));
        for (item, c) in batch.into_iter().zip(counts) {
            done(item, activation(c, high));
        }
    }
    // What is left: fewer than `LANES` networks of each size. Two or three
    // run as a batch whose other lanes idle; one takes `activate`.
    for (q, (queue, &len)) in queues.iter().zip(&lens).enumerate() {
        let ran = match queue[..len] {
            [a, b] => part(items, [a, b], q + 1, kernel, high, &net, &mut done),
            [a, b, c] => part(items, [a, b, c], q + 1, kernel, high, &net, &mut done),
            _ => false,
        };
        if !ran {
            queue[..len]
                .iter()
                .for_each(|&i| one(&mut items[i], &mut done));
        }
    }
}

/// Idle lanes' buffers for one hidden layer size, and the layout's length
/// they are zeros for.
type Idle = (Vec<f64>, usize);

thread_local! {
    /// The buffers of idle lanes ([`part`]), by hidden layer size: zeros
    /// for the layout they were made for (made again if the number of
    /// inputs changes), so their weights are zero. The kernel writes only
    /// their state, which no result reads.
    static IDLE: std::cell::RefCell<[Idle; MAX_HIDDEN]> =
        const { std::cell::RefCell::new([const { (Vec::new(), 0) }; MAX_HIDDEN]) };
}

/// The `N` networks of `which` (fewer than [`LANES`], with `h` hidden
/// neurons each) run as one batch, the other lanes idle; `false` (and
/// nothing run) if an index repeats. The lanes of a batch never mix, so
/// each network's outputs and state are those of `activate`.
fn part<T, const N: usize>(
    items: &mut [T],
    which: [usize; N],
    h: usize,
    kernel: Kernel<'_>,
    high: u64,
    net: &impl Fn(&mut T) -> &mut Spiking,
    done: &mut impl FnMut(&mut T, Activation),
) -> bool {
    let Ok(mut batch) = items.get_disjoint_mut(which) else {
        return false;
    };
    let len = Layout {
        n_in: kernel.input.len(),
        h,
        n_out: OUTPUTS,
    }
    .len();
    IDLE.with_borrow_mut(|idle| {
        let (idle, made_for) = &mut idle[h - 1];
        if *made_for != len {
            idle.clear();
            idle.resize((LANES - 1) * len, 0.0);
            *made_for = len;
        }
        let mut idle = idle.chunks_exact_mut(len);
        let mut real = batch.iter_mut();
        let bufs: Bufs<'_> = std::array::from_fn(|_| match real.next() {
            Some(item) => &mut *net(item).buf,
            None => idle.next().expect("enough idle lanes"),
        });
        let counts = kernel.run(h, bufs);
        for (item, c) in batch.into_iter().zip(counts) {
            done(item, activation(c, high));
        }
    });
    true
}

/// What every batch of one call runs with.
#[derive(Clone, Copy)]
struct Kernel<'a> {
    isa: Isa,
    input: &'a [f64],
    lif: Lif,
    steps: usize,
    currents: bool,
}

impl Kernel<'_> {
    /// The output spike counts of the networks of `bufs`, which have `h`
    /// hidden neurons (1 to [`MAX_HIDDEN`]).
    fn run(self, h: usize, bufs: Bufs<'_>) -> [[u64; OUTPUTS]; LANES] {
        let Kernel {
            isa,
            input,
            lif,
            steps,
            currents,
        } = self;
        if lif.c.to_bits() == 0 {
            run_h::<true>(isa, h, bufs, input, lif, steps, currents)
        } else {
            run_h::<false>(isa, h, bufs, input, lif, steps, currents)
        }
    }
}

/// The buffers of a batch's networks, each laid out (`Layout`) for the
/// input's length, the batch's hidden layer size and [`OUTPUTS`].
type Bufs<'a> = [&'a mut [f64]; LANES];

/// [`run`] for a hidden layer of `h` neurons, 1 to [`MAX_HIDDEN`],
/// compiled for `isa`.
fn run_h<const Z: bool>(
    isa: Isa,
    h: usize,
    nets: Bufs<'_>,
    input: &[f64],
    lif: Lif,
    steps: usize,
    currents: bool,
) -> [[u64; OUTPUTS]; LANES] {
    by_hidden_size!(h, H => match isa {
        Isa::Portable => run_portable::<H, Z>(nets, input, lif, steps, currents),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Isa::Avx2` is only chosen where the CPU has AVX2
        // (`Isa::detect`, or a test that checked the same).
        #[allow(unsafe_code)]
        Isa::Avx2 => unsafe {
            // Both tasks of the paper have two inputs: a kernel of its own.
            if input.len() == 2 {
                avx2::run::<H, 2, 2>(nets, input, lif, steps, currents)
            } else {
                avx2::run::<H, 0, MAX_INPUTS>(nets, input, lif, steps, currents)
            }
        },
    }, _ => unreachable!("{h} hidden"))
}

/// [`run`] for the target's baseline instruction set.
#[inline(never)]
fn run_portable<const H: usize, const Z: bool>(
    nets: Bufs<'_>,
    input: &[f64],
    lif: Lif,
    steps: usize,
    currents: bool,
) -> [[u64; OUTPUTS]; LANES] {
    run::<H, Z>(nets, input, lif, steps, currents)
}

/// [`run`] written out in AVX2 instructions, one 256-bit register per
/// lane array: callable only where the CPU has AVX2.
///
/// Left to the auto-vectoriser, [`run`] became about 390 instructions per
/// network evaluation on the \[M\] bench (`valgrind --tool=callgrind`):
/// half-width (128-bit) operations, spike comparisons turned into `u64`
/// masks through packs and shuffles, and each weight moved into its lane
/// one scalar at a time. Here every lane operation is one instruction, the
/// spike mask is the comparison's result itself, and the four networks'
/// buffers are transposed four elements at a time.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::{Bufs, Layout, Lif, Parts, LANES, MAX_INPUTS, OUTPUTS};
    use std::arch::x86_64::{
        __m128d, __m256d, __m256i, _mm256_add_pd, _mm256_and_pd, _mm256_blendv_pd,
        _mm256_castpd_si256, _mm256_cmp_pd, _mm256_extract_epi64, _mm256_max_pd, _mm256_mul_pd,
        _mm256_set1_pd, _mm256_set_m128d, _mm256_set_pd, _mm256_setzero_pd, _mm256_setzero_si256,
        _mm256_sub_epi64, _mm256_sub_pd, _mm256_unpackhi_pd, _mm256_unpacklo_pd, _mm_set_pd,
        _CMP_GT_OQ,
    };
    use std::mem::{offset_of, MaybeUninit};

    /// The four lanes of `v` as integers.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn lanes_u64(v: __m256i) -> [u64; LANES] {
        [
            _mm256_extract_epi64::<0>(v) as u64,
            _mm256_extract_epi64::<1>(v) as u64,
            _mm256_extract_epi64::<2>(v) as u64,
            _mm256_extract_epi64::<3>(v) as u64,
        ]
    }

    /// The four lanes of `v`, bit for bit.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn lanes(v: __m256d) -> [f64; LANES] {
        lanes_u64(_mm256_castpd_si256(v)).map(f64::from_bits)
    }

    /// Four values as one register, `x[0]` in lane 0.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn pack(x: [f64; LANES]) -> __m256d {
        _mm256_set_pd(x[3], x[2], x[1], x[0])
    }

    /// `s[k..k + 2]` as one 128-bit register.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn pair(s: &[f64], k: usize) -> __m128d {
        _mm_set_pd(s[k + 1], s[k])
    }

    /// `M` rows of `N` registers, each written (by [`gather`], or with
    /// zeros) before any is read. Zeroing them first, as `[[zero; N]; M]`
    /// does, cost a `memset` per batch: a fifth of \[M\]'s time at 8
    /// hidden neurons (docs/PERFORMANCE.md, follow-up 10).
    type Unwritten<const N: usize, const M: usize> = [[MaybeUninit<__m256d>; N]; M];

    /// Fresh [`Unwritten`] rows (this compiles to nothing).
    #[inline(always)]
    fn unwritten<const N: usize, const M: usize>() -> Unwritten<N, M> {
        [[MaybeUninit::uninit(); N]; M]
    }

    /// `rows` as the registers written into them.
    ///
    /// # Safety
    ///
    /// Every register of `rows` has been written.
    #[allow(unsafe_code)]
    #[inline(always)]
    unsafe fn written<const N: usize, const M: usize>(
        rows: &mut Unwritten<N, M>,
    ) -> &mut [[__m256d; N]; M] {
        // SAFETY: `MaybeUninit<T>` has the size, alignment and layout of
        // `T`, so an array of them has the layout of an array of `T`; the
        // caller has initialised every element.
        unsafe { &mut *(rows as *mut Unwritten<N, M>).cast::<[[__m256d; N]; M]>() }
    }

    /// Element `k` of each network's `src` into lane `l` of `dst[k]`, for
    /// every `k < dst.len()` (in place: for large layers a returned array
    /// is a copy). Every element of `dst` is written.
    ///
    /// `Caller` is any type of the caller's own, so that each caller gets
    /// a copy, which the compiler then inlines (a `target_feature`
    /// function cannot be `inline(always)`); shared, the copy was called.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn gather<Caller>(dst: &mut [MaybeUninit<__m256d>], src: [&[f64]; LANES]) {
        let n = dst.len();
        let [s0, s1, s2, s3] = src;
        let s = [&s0[..n], &s1[..n], &s2[..n], &s3[..n]];
        // Two elements of each network at a time: `a` holds networks 0
        // and 2, `b` networks 1 and 3, and the unpacks interleave them.
        // (Four at a time with a 4 x 4 transpose took more instructions:
        // the compiler splits an unaligned 256-bit load into 128-bit
        // halves and blends, docs/PERFORMANCE.md, follow-up 12.)
        let mut k = 0;
        while k + 2 <= n {
            let a = _mm256_set_m128d(pair(s[2], k), pair(s[0], k));
            let b = _mm256_set_m128d(pair(s[3], k), pair(s[1], k));
            for (d, t) in dst[k..k + 2]
                .iter_mut()
                .zip([_mm256_unpacklo_pd(a, b), _mm256_unpackhi_pd(a, b)])
            {
                d.write(t);
            }
            k += 2;
        }
        if k < n {
            dst[k].write(pack([s[0][k], s[1][k], s[2][k], s[3][k]]));
        }
    }

    /// The reverse of [`gather`]: lane `l` of `src[k]` into element `k`
    /// of network `l`'s `dst`, for every `k < src.len()`. `Caller` as
    /// for [`gather`].
    #[target_feature(enable = "avx2")]
    #[inline]
    fn scatter<Caller>(src: &[__m256d], dst: [&mut [f64]; LANES]) {
        let n = src.len();
        let [d0, d1, d2, d3] = dst;
        let (d0, d1, d2, d3) = (&mut d0[..n], &mut d1[..n], &mut d2[..n], &mut d3[..n]);
        // The reverse of `gather`'s unpacks: `a` holds two elements of
        // networks 0 and 2, `b` of networks 1 and 3.
        let mut k = 0;
        while k + 2 <= n {
            let [a0, a1, a2, a3] = lanes(_mm256_unpacklo_pd(src[k], src[k + 1]));
            let [b0, b1, b2, b3] = lanes(_mm256_unpackhi_pd(src[k], src[k + 1]));
            d0[k..k + 2].copy_from_slice(&[a0, a1]);
            d1[k..k + 2].copy_from_slice(&[b0, b1]);
            d2[k..k + 2].copy_from_slice(&[a2, a3]);
            d3[k..k + 2].copy_from_slice(&[b2, b3]);
            k += 2;
        }
        if k < n {
            let x = lanes(src[k]);
            (d0[k], d1[k], d2[k], d3[k]) = (x[0], x[1], x[2], x[3]);
        }
    }

    /// The largest hidden layer that [`run`] moves as one [`Whole`]; larger
    /// ones move part by part. Measured with `cpu_time`: with 12 to 16
    /// hidden neurons \[M\] took 418-423 us with every size as one block
    /// and 360-366 us with this bound (docs/PERFORMANCE.md, follow-up 12).
    const WHOLE_MAX_H: usize = 13;

    /// A batch of two-input networks with `H` hidden neurons, one register
    /// per element of their buffers and in the buffers' order (`Layout`):
    /// lane `l` of each holds network `l`'s. Moving the buffers in is then
    /// one run of [`gather`] and moving the state out one of [`scatter`],
    /// instead of one per part, most of which are shorter than a register
    /// pair (docs/PERFORMANCE.md, follow-up 12). The input neurons'
    /// potentials come last: with input currents, which leave them alone,
    /// both runs stop short of them; with input neurons they move in and
    /// out as a run of their own.
    #[repr(C)]
    struct Whole<const H: usize> {
        w_in: [[__m256d; H]; 2],
        w_rec: [[__m256d; H]; H],
        w_out: [[__m256d; H]; OUTPUTS],
        m_hidden: [__m256d; H],
        m_out: [__m256d; OUTPUTS],
        s_prev: [__m256d; H],
        m_in: [__m256d; 2],
    }

    impl<const H: usize> Whole<H> {
        /// Registers in all.
        const LEN: usize = size_of::<Self>() / size_of::<__m256d>();
        /// Where the state (`m_hidden`) starts: the weights come before it.
        const STATE: usize = offset_of!(Self, m_hidden) / size_of::<__m256d>();
        /// Where the input neurons' potentials start: the state ends with
        /// them.
        const M_IN: usize = offset_of!(Self, m_in) / size_of::<__m256d>();

        /// The registers of an unwritten batch, in order.
        fn unwritten(w: &mut MaybeUninit<Self>) -> &mut [MaybeUninit<__m256d>] {
            // SAFETY: `Whole` is `repr(C)` and made only of arrays of
            // `__m256d`, so it is `LEN` registers in a row with no padding,
            // and `MaybeUninit<__m256d>` has the layout of `__m256d`.
            #[allow(unsafe_code)]
            unsafe {
                std::slice::from_raw_parts_mut(w.as_mut_ptr().cast(), Self::LEN)
            }
        }

        /// The registers of the batch, in order.
        fn registers(&self) -> &[__m256d] {
            // SAFETY: as in `unwritten`.
            #[allow(unsafe_code)]
            unsafe {
                std::slice::from_raw_parts((self as *const Self).cast(), Self::LEN)
            }
        }
    }

    /// The LIF constants in every lane.
    #[derive(Clone, Copy)]
    struct LifLanes {
        a: __m256d,
        b: __m256d,
        c: __m256d,
        threshold: __m256d,
        zero: __m256d,
    }

    impl LifLanes {
        /// [`Lif::step`] in every lane, given `i + a` (the scalar code adds
        /// `a` to the current first, so this is the same rounding): the
        /// same function bit for bit for the states this kernel sees, as
        /// for `Lif::step_lanes`. `max_pd(x, 0)` is `x > 0 ? x : +0.0`,
        /// the comparison is `v > threshold` (all ones if true), and the
        /// reset takes `c` where that mask is set.
        #[target_feature(enable = "avx2")]
        #[inline]
        fn step(self, m: &mut __m256d, i_plus_a: __m256d) -> __m256d {
            let x = _mm256_add_pd(*m, _mm256_sub_pd(i_plus_a, _mm256_mul_pd(self.b, *m)));
            let v = _mm256_max_pd(x, self.zero);
            let spike = _mm256_cmp_pd::<_CMP_GT_OQ>(v, self.threshold);
            *m = _mm256_blendv_pd(v, self.c, spike);
            spike
        }
    }

    /// One batch's network step: the weights, the potentials, the output
    /// spike counts so far and scratch for the hidden currents.
    struct Step<'a, const H: usize, const CAP: usize> {
        l: LifLanes,
        /// The number of inputs.
        n_in: usize,
        /// Each input plus `a`.
        drive: &'a [__m256d; CAP],
        /// With input currents: each hidden neuron's weighted input sum,
        /// the same at every step, in place of the input neurons.
        hidden_drive: Option<&'a [__m256d; H]>,
        w_in: &'a [[__m256d; H]; CAP],
        w_rec: &'a [[__m256d; H]; H],
        w_out: &'a [[__m256d; H]; OUTPUTS],
        m_in: &'a mut [__m256d; CAP],
        m_hidden: &'a mut [__m256d; H],
        m_out: &'a mut [__m256d; OUTPUTS],
        counts: [__m256i; OUTPUTS],
        current: [__m256d; H],
    }

    impl<const H: usize, const CAP: usize> Step<'_, H, CAP> {
        /// One network step from the previous step's hidden spikes `prev`;
        /// this step's go to `spikes`. (The indices address several arrays
        /// at once, as in the scalar kernel.)
        #[allow(clippy::needless_range_loop)]
        #[target_feature(enable = "avx2")]
        #[inline]
        fn step(&mut self, prev: &[__m256d; H], spikes: &mut [__m256d; H]) {
            let l = self.l;
            // This step's input currents of the hidden neurons (read in
            // place with input currents: a copy per step was a `memcpy`).
            let current = if let Some(d) = self.hidden_drive {
                d
            } else {
                let current = &mut self.current;
                if self.n_in == 0 {
                    *current = [l.zero; H];
                } else {
                    let s = l.step(&mut self.m_in[0], self.drive[0]);
                    for j in 0..H {
                        current[j] = _mm256_and_pd(self.w_in[0][j], s);
                    }
                    for i in 1..self.n_in {
                        let s = l.step(&mut self.m_in[i], self.drive[i]);
                        for j in 0..H {
                            current[j] =
                                _mm256_add_pd(current[j], _mm256_and_pd(self.w_in[i][j], s));
                        }
                    }
                }
                &self.current
            };
            for j in 0..H {
                let mut i = current[j];
                for k in 0..H {
                    i = _mm256_add_pd(i, _mm256_and_pd(self.w_rec[j][k], prev[k]));
                }
                spikes[j] = l.step(&mut self.m_hidden[j], _mm256_add_pd(i, l.a));
            }
            for o in 0..OUTPUTS {
                let mut i = _mm256_and_pd(self.w_out[o][0], spikes[0]);
                for j in 1..H {
                    i = _mm256_add_pd(i, _mm256_and_pd(self.w_out[o][j], spikes[j]));
                }
                let s = l.step(&mut self.m_out[o], _mm256_add_pd(i, l.a));
                // A spike's mask is -1 as an integer.
                self.counts[o] = _mm256_sub_epi64(self.counts[o], _mm256_castpd_si256(s));
            }
        }
    }

    /// A batch's weights in registers: input, recurrent and output.
    type Weights<'a, const H: usize, const CAP: usize> = (
        &'a [[__m256d; H]; CAP],
        &'a [[__m256d; H]; H],
        &'a [[__m256d; H]; OUTPUTS],
    );

    /// The network steps of a batch whose weights and state are in
    /// registers: the output spike counts, and whether the last step's
    /// hidden spikes are in `spikes` (else in `prev`; the two take turns,
    /// as for large layers a copy per step would cost more than the step).
    #[allow(clippy::too_many_arguments)]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn simulate<const H: usize, const CAP: usize>(
        l: LifLanes,
        input: &[f64],
        steps: usize,
        currents: bool,
        w: Weights<'_, H, CAP>,
        m_in: &mut [__m256d; CAP],
        m_hidden: &mut [__m256d; H],
        m_out: &mut [__m256d; OUTPUTS],
        prev: &mut [__m256d; H],
        spikes: &mut [__m256d; H],
    ) -> ([__m256i; OUTPUTS], bool) {
        let (w_in, w_rec, w_out) = w;
        let n_in = input.len();
        let zero = l.zero;
        let mut drive = [zero; CAP];
        for (d, &x) in drive.iter_mut().zip(input) {
            *d = _mm256_add_pd(_mm256_set1_pd(x), l.a);
        }
        // Input currents: `0.0 + w x` summed over the inputs in order, as
        // `Spiking::run_fixed` sums them.
        let mut hidden_drive = [zero; H];
        if currents {
            for (i, w) in w_in[..n_in].iter().enumerate() {
                let x = _mm256_set1_pd(input[i]);
                for (d, w) in hidden_drive.iter_mut().zip(w) {
                    *d = _mm256_add_pd(*d, _mm256_mul_pd(*w, x));
                }
            }
        }
        let mut net = Step {
            l,
            n_in,
            drive: &drive,
            hidden_drive: currents.then_some(&hidden_drive),
            w_in,
            w_rec,
            w_out,
            m_in,
            m_hidden,
            m_out,
            counts: [_mm256_setzero_si256(); OUTPUTS],
            current: [zero; H],
        };
        let mut left = steps;
        while left >= 2 {
            net.step(prev, spikes);
            net.step(spikes, prev);
            left -= 2;
        }
        if left == 1 {
            net.step(prev, spikes);
        }
        (net.counts, left == 1)
    }

    /// Each lane's output spike counts.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn counts_of(counts: [__m256i; OUTPUTS]) -> [[u64; OUTPUTS]; LANES] {
        let mut out = [[0; OUTPUTS]; LANES];
        for (o, c) in counts.into_iter().enumerate() {
            for (lane, n) in out.iter_mut().zip(lanes_u64(c)) {
                lane[o] = n;
            }
        }
        out
    }

    /// [`run`] for two inputs: the batch as one [`Whole`].
    #[target_feature(enable = "avx2")]
    #[inline]
    fn run_whole<const H: usize>(
        nets: Bufs<'_>,
        input: &[f64],
        l: LifLanes,
        steps: usize,
        currents: bool,
    ) -> [[u64; OUTPUTS]; LANES] {
        let (len, state) = (Whole::<H>::LEN, Whole::<H>::STATE);
        // `Layout` for 2 inputs and 3 outputs: the state starts after
        // 2H + H^2 + 3H weights and holds H + 3 + H + 2 values, `m_in` last.
        const { assert!(OUTPUTS == 3) };
        const {
            assert!(
                Whole::<H>::LEN == H * H + 7 * H + 5
                    && Whole::<H>::STATE == H * H + 5 * H
                    && Whole::<H>::M_IN == Whole::<H>::LEN - 2
            )
        };
        let m = Whole::<H>::M_IN;
        let [n0, n1, n2, n3] = nets;
        let [b0, b1, b2, b3] = [
            &mut n0[..len],
            &mut n1[..len],
            &mut n2[..len],
            &mut n3[..len],
        ];
        let mut batch = MaybeUninit::<Whole<H>>::uninit();
        let regs = Whole::unwritten(&mut batch);
        let (most, m_in) = regs.split_at_mut(m);
        gather::<Whole<H>>(most, [&b0[..m], &b1[..m], &b2[..m], &b3[..m]]);
        // With input currents `m_in` is left alone: neither moved in nor out.
        if currents {
            m_in.fill(MaybeUninit::new(l.zero));
        } else {
            gather::<[Whole<H>; 2]>(m_in, [&b0[m..], &b1[m..], &b2[m..], &b3[m..]]);
        }
        // SAFETY: the gathers (or the fill) wrote every register of the batch.
        #[allow(unsafe_code)]
        let batch = unsafe { batch.assume_init_mut() };
        let Whole {
            w_in,
            w_rec,
            w_out,
            m_hidden,
            m_out,
            s_prev,
            m_in,
        } = batch;
        let mut spikes = [l.zero; H];
        let (counts, last_in_spikes) = simulate(
            l,
            input,
            steps,
            currents,
            (w_in, w_rec, w_out),
            m_in,
            m_hidden,
            m_out,
            s_prev,
            &mut spikes,
        );
        if last_in_spikes {
            *s_prev = spikes;
        }
        let regs = batch.registers();
        scatter::<Whole<H>>(
            &regs[state..m],
            [
                &mut b0[state..m],
                &mut b1[state..m],
                &mut b2[state..m],
                &mut b3[state..m],
            ],
        );
        if !currents {
            scatter::<[Whole<H>; 2]>(
                &regs[m..],
                [&mut b0[m..], &mut b1[m..], &mut b2[m..], &mut b3[m..]],
            );
        }
        counts_of(counts)
    }

    /// See [`super::run`]: every lane adds the same terms in the same
    /// order. One change is exact: each sum starts from its first term
    /// instead of from `+0.0`. `+0.0 + t` is `t` for every `t` but `-0.0`,
    /// and no weight is `-0.0` (`Layout`), so no term is.
    ///
    /// `NI` is the number of inputs if it is known at compile time, else
    /// 0 (then it is `input.len()`); `CAP` is the length of the input
    /// arrays: `NI`, or [`MAX_INPUTS`].
    #[target_feature(enable = "avx2")]
    #[inline(never)]
    pub(super) fn run<const H: usize, const NI: usize, const CAP: usize>(
        nets: Bufs<'_>,
        input: &[f64],
        lif: Lif,
        steps: usize,
        currents: bool,
    ) -> [[u64; OUTPUTS]; LANES] {
        let n_in = if NI > 0 { NI } else { input.len() };
        debug_assert!(n_in == input.len() && n_in <= CAP && CAP <= MAX_INPUTS);
        let l = LifLanes {
            a: _mm256_set1_pd(lif.a),
            b: _mm256_set1_pd(lif.b),
            c: _mm256_set1_pd(lif.c),
            threshold: _mm256_set1_pd(lif.threshold),
            zero: _mm256_setzero_pd(),
        };
        if NI == 2 && H <= WHOLE_MAX_H {
            return run_whole::<H>(nets, input, l, steps, currents);
        }
        let layout = Layout {
            n_in,
            h: H,
            n_out: OUTPUTS,
        };
        let mut p = nets.map(|b| Parts::of(b, layout));
        let zero = l.zero;
        macro_rules! parts {
            ($part:ident) => {
                [&*p[0].$part, &*p[1].$part, &*p[2].$part, &*p[3].$part]
            };
        }
        macro_rules! parts_mut {
            ($part:ident) => {{
                let [q0, q1, q2, q3] = &mut p;
                [
                    &mut *q0.$part,
                    &mut *q1.$part,
                    &mut *q2.$part,
                    &mut *q3.$part,
                ]
            }};
        }
        // Row `$r` (of `$n` elements) of part `$part` of each network.
        macro_rules! rows {
            ($part:ident, $r:expr, $n:expr) => {{
                let (r, n) = ($r, $n);
                [
                    &p[0].$part[r * n..],
                    &p[1].$part[r * n..],
                    &p[2].$part[r * n..],
                    &p[3].$part[r * n..],
                ]
            }};
        }
        // The weights and the hidden and output potentials: every
        // register is written (`gather` writes whole rows; unused input
        // rows get zeros), so none needs zeroing first.
        let mut w_in = unwritten::<H, CAP>();
        let mut m_in = [zero; CAP];
        for i in 0..n_in {
            gather::<[(); H]>(&mut w_in[i], rows!(w_in, i, H));
            m_in[i] = pack([p[0].m_in[i], p[1].m_in[i], p[2].m_in[i], p[3].m_in[i]]);
        }
        for w in &mut w_in[n_in..] {
            w.fill(MaybeUninit::new(zero));
        }
        let mut w_rec = unwritten::<H, H>();
        for (j, w) in w_rec.iter_mut().enumerate() {
            gather::<[(); H]>(w, rows!(w_rec, j, H));
        }
        let mut w_out = unwritten::<H, OUTPUTS>();
        for (o, w) in w_out.iter_mut().enumerate() {
            gather::<[(); H]>(w, rows!(w_out, o, H));
        }
        let mut states = unwritten::<H, 2>();
        gather::<[(); H]>(&mut states[0], parts!(m_hidden));
        gather::<[(); H]>(&mut states[1], parts!(s_prev));
        let mut outputs = unwritten::<OUTPUTS, 1>();
        gather::<[[(); H]; 2]>(&mut outputs[0], parts!(m_out));
        // SAFETY: every register of these was written just above: rows
        // `..n_in` of `w_in` and all the others by `gather`, rows `n_in..`
        // of `w_in` by `fill`.
        #[allow(unsafe_code)]
        let (w_in, w_rec, w_out, [m_hidden, prev], [m_out]) = unsafe {
            (
                written(&mut w_in),
                written(&mut w_rec),
                written(&mut w_out),
                written(&mut states),
                written(&mut outputs),
            )
        };
        let mut spikes = [zero; H];
        let (counts, last_in_spikes) = simulate(
            l,
            input,
            steps,
            currents,
            (w_in, w_rec, w_out),
            &mut m_in,
            m_hidden,
            m_out,
            prev,
            &mut spikes,
        );
        // The last step's spikes (without a copy into `prev`).
        let last = if last_in_spikes { &spikes } else { &*prev };
        for (i, m) in m_in[..n_in].iter().enumerate() {
            let x = lanes(*m);
            for (q, x) in p.iter_mut().zip(x) {
                q.m_in[i] = x;
            }
        }
        scatter::<[(); H]>(m_hidden, parts_mut!(m_hidden));
        scatter::<[(); H]>(last, parts_mut!(s_prev));
        scatter::<[[(); H]; 2]>(m_out, parts_mut!(m_out));
        counts_of(counts)
    }
}

/// One network on its own.
#[inline(always)]
fn single<T>(
    item: &mut T,
    input: &[f64],
    params: &NetParams,
    net: &impl Fn(&mut T) -> &mut Spiking,
    done: &mut impl FnMut(&mut T, Activation),
) {
    let a = net(item).activate(input, params);
    done(item, a);
}

impl Lif {
    /// [`Lif::step`] in every lane, written with comparisons, which vector
    /// units do in one instruction. For the states this kernel sees it is
    /// the same function bit for bit:
    ///
    /// - `max(x, 0)` is `x` if `x > 0`, else `+0.0` (NaN included). The two
    ///   could differ only at `x = -0.0`, and `x` is `-0.0` only if `m` is,
    ///   which needs the reset value `c` to be `-0.0` (excluded by the caller).
    /// - `v > threshold` is the sign bit of `threshold - v` for finite
    ///   values unless the threshold is `-0.0` (excluded by the caller).
    /// - With `ZERO_C` (`c` is `+0.0`) the reset is `v` with the spiking
    ///   lanes cleared.
    #[inline(always)]
    fn step_lanes<const ZERO_C: bool>(self, m: &mut Lane, i: &Lane) -> Mask {
        let mut mask = [0; LANES];
        for l in 0..LANES {
            let x = m[l] + (i[l] + self.a - self.b * m[l]);
            let v = if x > 0.0 { x } else { 0.0 };
            mask[l] = u64::from(v > self.threshold).wrapping_neg();
            let reset = if ZERO_C {
                0
            } else {
                self.c.to_bits() & mask[l]
            };
            m[l] = f64::from_bits(reset | (v.to_bits() & !mask[l]));
        }
        mask
    }
}

/// `acc += gate(w, s)` in every lane.
#[inline(always)]
fn add_gated(acc: &mut Lane, w: &Lane, s: &Mask) {
    for l in 0..LANES {
        acc[l] += gate(w[l], s[l]);
    }
}

/// `steps` network steps of [`LANES`] networks with `H` hidden neurons
/// each; returns each network's output spike counts. Inlined into
/// [`run_portable`]; the AVX2 copy is module `avx2`.
#[inline(always)]
fn run<const H: usize, const ZERO_C: bool>(
    mut nets: Bufs<'_>,
    input: &[f64],
    lif: Lif,
    steps: usize,
    currents: bool,
) -> [[u64; OUTPUTS]; LANES] {
    let n_in = input.len();
    // Lane-major copies of the weights and the state.
    let mut w_in = [[[0.0; LANES]; H]; MAX_INPUTS];
    let mut w_rec = [[[0.0; LANES]; H]; H];
    let mut w_out = [[[0.0; LANES]; H]; OUTPUTS];
    let mut m_in = [[0.0; LANES]; MAX_INPUTS];
    let mut m_hidden = [[0.0; LANES]; H];
    let mut prev = [[0u64; LANES]; H];
    let mut m_out = [[0.0; LANES]; OUTPUTS];
    let layout = Layout {
        n_in,
        h: H,
        n_out: OUTPUTS,
    };
    for (l, n) in nets.iter_mut().enumerate() {
        let p = Parts::of(n, layout);
        for (i, row) in p.w_in.chunks_exact(H).enumerate() {
            for j in 0..H {
                w_in[i][j][l] = row[j];
            }
            m_in[i][l] = p.m_in[i];
        }
        let rec = &p.w_rec[..H * H];
        let out = &p.w_out[..OUTPUTS * H];
        for j in 0..H {
            for k in 0..H {
                w_rec[j][k][l] = rec[j * H + k];
            }
            m_hidden[j][l] = p.m_hidden[j];
            prev[j][l] = p.s_prev[j].to_bits();
        }
        for o in 0..OUTPUTS {
            for j in 0..H {
                w_out[o][j][l] = out[o * H + j];
            }
            m_out[o][l] = p.m_out[o];
        }
    }
    // With input currents the hidden drive is the same at every step,
    // summed as in `Spiking::run_fixed`.
    let mut drive = [[0.0; LANES]; H];
    if currents {
        for (&x, w) in input.iter().zip(&w_in) {
            for j in 0..H {
                for l in 0..LANES {
                    drive[j][l] += w[j][l] * x;
                }
            }
        }
    }
    let mut counts = [[0u64; LANES]; OUTPUTS];
    for _ in 0..steps {
        let mut current = drive;
        if !currents {
            for ((m, &x), w) in m_in.iter_mut().zip(input).zip(&w_in) {
                let s = lif.step_lanes::<ZERO_C>(m, &[x; LANES]);
                for j in 0..H {
                    add_gated(&mut current[j], &w[j], &s);
                }
            }
        }
        let mut spikes = [[0u64; LANES]; H];
        for j in 0..H {
            let mut i = current[j];
            for k in 0..H {
                add_gated(&mut i, &w_rec[j][k], &prev[k]);
            }
            spikes[j] = lif.step_lanes::<ZERO_C>(&mut m_hidden[j], &i);
        }
        for o in 0..OUTPUTS {
            let mut i = [0.0; LANES];
            for j in 0..H {
                add_gated(&mut i, &w_out[o][j], &spikes[j]);
            }
            let s = lif.step_lanes::<ZERO_C>(&mut m_out[o], &i);
            for l in 0..LANES {
                counts[o][l] += s[l] & 1;
            }
        }
        prev = spikes;
    }
    let mut out = [[0; OUTPUTS]; LANES];
    for (l, n) in nets.iter_mut().enumerate() {
        let p = Parts::of(n, layout);
        for (m, lanes) in p.m_in.iter_mut().zip(&m_in) {
            *m = lanes[l];
        }
        for j in 0..H {
            p.m_hidden[j] = m_hidden[j][l];
            p.s_prev[j] = f64::from_bits(prev[j][l]);
        }
        for o in 0..OUTPUTS {
            p.m_out[o] = m_out[o][l];
            out[l][o] = counts[o][l];
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::net::spiking::tests::test_input;
    use crate::net::InitSpec;
    use crate::rng::rng_from_seed;

    fn state_bits(n: &Spiking) -> Vec<u64> {
        let (m_in, m_hidden, m_out) = n.potentials();
        m_in.iter()
            .chain(m_hidden)
            .chain(m_out)
            .map(|m| m.to_bits())
            .chain(n.prev_masks())
            .collect()
    }

    /// A population of mixed hidden sizes (some beyond the lane kernels),
    /// evaluated together and one by one: every network's outputs and
    /// state agree bit for bit after every call.
    #[test]
    fn batches_match_one_at_a_time() {
        let mut rng = rng_from_seed(0x1a7e5);
        let codings = [InputCoding::Neurons, InputCoding::Currents];
        for (n_in, input_coding) in [0, 1, 2, 3, 6, 8, 9]
            .into_iter()
            .flat_map(|n| codings.map(|c| (n, c)))
        {
            for (round, steps) in [5, 4, 1, 7, 2].into_iter().enumerate() {
                let p = NetParams {
                    network_steps: steps,
                    high_spikes: 1 + round % steps.min(4),
                    lif_threshold: [1.0, 0.0, 0.7, -0.2, 1.0][round],
                    lif_c: [0.0, 0.0, 0.3, 0.0, -0.1][round],
                    input_coding,
                    ..NetParams::default()
                };
                let mut nets: Vec<Spiking> = (0..61)
                    .map(|k| {
                        let init = InitSpec {
                            hidden: [1, 2, 3, 2, 1, 3, 4, 9, 5, 6, 7, 8, 3, 12, 16, 17][k % 16],
                            connection_prob: [1.0, 0.8, 0.5, 0.3][k % 4],
                        };
                        let mut n = Spiking::random(n_in, &init, &p, &mut rng);
                        if k % 3 == 0 {
                            n.mutate(&p, &mut rng);
                        }
                        n
                    })
                    .collect();
                let mut alone = nets.clone();
                for call in 0..8 {
                    let x = test_input(&mut rng, n_in, call % 4 == 3);
                    let mut got = vec![None; nets.len()];
                    let mut tagged: Vec<(usize, &mut Spiking)> =
                        nets.iter_mut().enumerate().collect();
                    Spiking::activate_all(
                        &mut tagged,
                        &x,
                        &p,
                        |t| &mut *t.1,
                        |t, a| {
                            assert!(got[t.0].replace(a).is_none(), "{} twice", t.0);
                        },
                    );
                    for (k, (n, a)) in nets.iter().zip(&mut alone).enumerate() {
                        let want = a.activate(&x, &p);
                        assert_eq!(
                            got[k],
                            Some(want),
                            "net {k}, n_in {n_in}, {input_coding:?}, round {round}"
                        );
                        assert_eq!(state_bits(n), state_bits(a), "net {k} state");
                    }
                }
            }
        }
    }

    /// The kernels compiled for each instruction set this CPU has give the
    /// same outputs and states bit for bit (on a CPU without AVX2 there is
    /// only the portable one, and nothing to compare).
    #[test]
    fn instruction_sets_agree() {
        let isas = [Isa::Portable, Isa::detect()];
        let mut rng = rng_from_seed(0x15a);
        let codings = [InputCoding::Neurons, InputCoding::Currents];
        for (n_in, input_coding) in [1, 2, 6].into_iter().flat_map(|n| codings.map(|c| (n, c))) {
            // Odd and even step counts (the last step's spikes are kept
            // in either buffer), and none.
            for (steps, c) in [(5, 0.0), (5, 0.25), (3, 0.0), (4, 0.25), (2, 0.0), (0, 0.0)] {
                let p = NetParams {
                    network_steps: steps,
                    lif_c: c,
                    input_coding,
                    ..NetParams::default()
                };
                let nets: Vec<Spiking> = (0..80)
                    .map(|k| {
                        let init = InitSpec {
                            hidden: 1 + k % MAX_HIDDEN,
                            connection_prob: [1.0, 0.6, 0.3][k % 3],
                        };
                        Spiking::random(n_in, &init, &p, &mut rng)
                    })
                    .collect();
                let mut copies = [nets.clone(), nets];
                for call in 0..6 {
                    let x = test_input(&mut rng, n_in, call % 3 == 2);
                    let mut outputs = [vec![None; 80], vec![None; 80]];
                    for ((isa, nets), got) in isas.iter().zip(&mut copies).zip(&mut outputs) {
                        let mut tagged: Vec<(usize, &mut Spiking)> =
                            nets.iter_mut().enumerate().collect();
                        let n = tagged.len();
                        activate_some_with(
                            *isa,
                            &mut tagged,
                            0..n,
                            &x,
                            &p,
                            |t| &mut *t.1,
                            |t, a| {
                                got[t.0] = Some(a);
                            },
                        );
                    }
                    assert_eq!(
                        outputs[0], outputs[1],
                        "n_in {n_in}, {input_coding:?}, steps {steps}, call {call}"
                    );
                    for (a, b) in copies[0].iter().zip(&copies[1]) {
                        assert_eq!(state_bits(a), state_bits(b), "n_in {n_in}, call {call}");
                    }
                }
            }
        }
    }

    /// `activate_set` on a subset of a population (given out of order, one
    /// index twice) changes exactly the picked networks, as `activate` does,
    /// once per occurrence.
    #[test]
    fn a_set_matches_one_at_a_time() {
        let mut rng = rng_from_seed(0x5e7);
        let p = NetParams::default();
        let mut nets: Vec<Spiking> = (0..40)
            .map(|k| {
                let init = InitSpec {
                    hidden: [1, 2, 3, 1, 17][k % 5],
                    connection_prob: 0.8,
                };
                Spiking::random(2, &init, &p, &mut rng)
            })
            .collect();
        let mut alone = nets.clone();
        let set = [
            31, 2, 7, 12, 17, 22, 27, 3, 8, 13, 18, 23, 28, 33, 38, 5, 0, 25, 5,
        ];
        for call in 0..6 {
            let x = test_input(&mut rng, 2, call % 3 == 2);
            set_matches_alone(&mut nets, &mut alone, &set, &x, &p, "");
        }
    }

    /// `activate_set` of `set` on `nets`, and `activate` once per
    /// occurrence on the same networks in `alone`: every network's outputs
    /// and state agree bit for bit (`context` is for the failure message).
    fn set_matches_alone(
        nets: &mut [Spiking],
        alone: &mut [Spiking],
        set: &[usize],
        x: &[f64],
        p: &NetParams,
        context: &str,
    ) {
        let mut got: Vec<Vec<Activation>> = vec![Vec::new(); nets.len()];
        let mut tagged: Vec<(usize, &mut Spiking)> = nets.iter_mut().enumerate().collect();
        Spiking::activate_set(
            &mut tagged,
            set,
            x,
            p,
            |t| &mut *t.1,
            |t, a| got[t.0].push(a),
        );
        for (k, (n, a)) in nets.iter().zip(alone).enumerate() {
            let want: Vec<Activation> = set
                .iter()
                .filter(|&&i| i == k)
                .map(|_| a.activate(x, p))
                .collect();
            assert_eq!(got[k], want, "net {k}{context}");
            assert_eq!(state_bits(n), state_bits(a), "net {k} state{context}");
        }
    }

    /// Sets that leave two or three networks of a size, as \[A\]'s do, run
    /// them in batches with idle lanes: every network's outputs and state
    /// agree bit for bit with `activate` one at a time, after every call,
    /// across input lengths (the idle lanes' buffers are made again for
    /// each) and with a repeated index.
    #[test]
    fn part_batches_match_one_at_a_time() {
        let mut rng = rng_from_seed(0x1d1e);
        let codings = [InputCoding::Neurons, InputCoding::Currents];
        for (n_in, input_coding) in [2, 0, 1, 3, 8, 2]
            .into_iter()
            .flat_map(|n| codings.map(|c| (n, c)))
        {
            for (steps, c) in [(5, 0.0), (4, 0.2), (1, 0.0)] {
                let p = NetParams {
                    network_steps: steps,
                    high_spikes: steps.min(3),
                    lif_c: c,
                    input_coding,
                    ..NetParams::default()
                };
                let mut nets: Vec<Spiking> = [1, 1, 1, 3, 3, 6, 6, 6, 16, 16, 2, 9]
                    .iter()
                    .enumerate()
                    .map(|(k, &hidden)| {
                        let init = InitSpec {
                            hidden,
                            connection_prob: [1.0, 0.6, 0.3][k % 3],
                        };
                        Spiking::random(n_in, &init, &p, &mut rng)
                    })
                    .collect();
                let mut alone = nets.clone();
                let sets: [&[usize]; 4] = [
                    &[0, 1, 3, 4, 10],
                    &[5, 6, 7, 8, 9, 2, 11],
                    &[7, 5, 7],
                    &[2, 0, 1, 6, 5, 9, 8],
                ];
                for call in 0..12 {
                    let set = sets[call % sets.len()];
                    let x = test_input(&mut rng, n_in, call % 4 == 3);
                    let context = format!(", n_in {n_in}, {input_coding:?}, call {call}");
                    set_matches_alone(&mut nets, &mut alone, set, &x, &p, &context);
                }
            }
        }
    }

    /// The loop that prefetches (taken for populations of
    /// `prefetch::MIN_ITEMS` and more) gives the outputs, in the order, and the
    /// states of the loop that does not, on a set given out of order with
    /// one index twice and on a whole population.
    #[test]
    fn prefetching_changes_nothing() {
        let mut rng = rng_from_seed(0xfe7c);
        let p = NetParams {
            input_coding: InputCoding::Currents,
            ..NetParams::default()
        };
        let nets: Vec<Spiking> = (0..150)
            .map(|k| {
                let init = InitSpec {
                    hidden: [1, 2, 3, 8, 17, 5][k % 6],
                    connection_prob: 0.7,
                };
                Spiking::random(2, &init, &p, &mut rng)
            })
            .collect();
        let mut set: Vec<usize> = (0..150).rev().step_by(3).collect();
        set.push(11);
        assert_eq!(set.iter().filter(|&&i| i == 11).count(), 2);
        let mut copies = [nets.clone(), nets];
        for call in 0..6 {
            let x = test_input(&mut rng, 2, call % 3 == 2);
            let which: Vec<usize> = if call % 2 == 0 {
                set.clone()
            } else {
                (0..150).collect()
            };
            /// The activations of `nets` at `which`, in order, through
            /// the loop with or without prefetching.
            fn run<const PREFETCH: bool>(
                nets: &mut [Spiking],
                which: &[usize],
                x: &[f64],
                p: &NetParams,
            ) -> Vec<(usize, Activation)> {
                let mut got = Vec::new();
                let mut tagged: Vec<(usize, &mut Spiking)> = nets.iter_mut().enumerate().collect();
                queue_and_run::<_, PREFETCH>(
                    Isa::detect(),
                    &mut tagged,
                    which.iter().copied(),
                    x,
                    p,
                    |t| &mut *t.1,
                    |t, a| got.push((t.0, a)),
                );
                got
            }
            let [plain, ahead] = &mut copies;
            let got = [
                run::<false>(plain, &which, &x, &p),
                run::<true>(ahead, &which, &x, &p),
            ];
            assert_eq!(got[0].len(), which.len());
            assert_eq!(got[0], got[1], "call {call}");
            for (a, b) in copies[0].iter().zip(&copies[1]) {
                assert_eq!(state_bits(a), state_bits(b), "call {call}");
            }
        }
    }
}
