//! Step outputs a batch keeps between calls to hand out again. A step returns some sixty numpy
//! arrays and dicts, and making them costs more than stepping a dozen environments (the vector
//! benchmark, `make bench-vector`, measures both). A batch keeps the last two sets it handed
//! out, and a later step fills a set again instead of making a new one, but only when no one
//! else can see it:
//! every object is back to the references the set itself holds, has no weak references, and
//! its array header (data, shape, strides, dtype, flags) is as it was made. A caller that keeps
//! a step's arrays (a rollout buffer, `VecNormalize`'s last observations, a view of one of
//! them) keeps them unchanged: the batch then makes a new set.

use numpy::npyffi::PyArrayObject;
use numpy::{PyUntypedArray, PyUntypedArrayMethods};
use pyo3::prelude::*;

/// Sets an [`OutputCache`] keeps: the set handed out by the last step is still held by the
/// caller's variables while the next step runs; the one before is usually free.
const CACHED_SETS: usize = 2;

/// Steps in a row that found no cached set free, after which new sets are handed out without
/// being cached (a caller that keeps every step's results, e.g. in a list, would otherwise pay
/// for marking and copying sets never filled again).
const MISSES_BEFORE_FRESH: u32 = 4;
/// Past [`MISSES_BEFORE_FRESH`], one new set in this many is cached still, so that a caller
/// who stops holding them gets cached sets back.
const RETRY_EVERY: u32 = 32;

/// What tells that an array is as the set made it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Header {
    data: usize,
    nd: i32,
    dims: [isize; 2],
    strides: [isize; 2],
    descr: usize,
    flags: i32,
    weak_refs: bool,
}

/// An array's header (the first two dimensions and strides suffice: every cached array has at
/// most two, and `nd` tells if that changed).
#[allow(unsafe_code)]
fn header(array: &Bound<'_, PyUntypedArray>) -> Header {
    // SAFETY: `as_array_ptr` points at a live ndarray (borrowed through `array`, with the GIL
    // held); its fields are read, not written, and `dimensions`/`strides` hold `nd` entries.
    unsafe {
        let a = &*array.as_array_ptr().cast::<PyArrayObject>();
        let f = &a.fields;
        let nd = f.nd;
        let at = |p: *mut isize, k: i32| if k < nd { *p.add(k as usize) } else { 0 };
        Header {
            data: f.data as usize,
            nd,
            dims: [at(f.dimensions, 0), at(f.dimensions, 1)],
            strides: [at(f.strides, 0), at(f.strides, 1)],
            descr: f.descr as usize,
            flags: f.flags,
            weak_refs: !f.weakreflist.is_null(),
        }
    }
}

/// The object's reference count (`get_refcnt` is deprecated for free-threaded builds, where
/// counts are split; this crate is built for the GIL's).
#[allow(unsafe_code)]
fn refs(object: &Bound<'_, PyAny>) -> isize {
    // SAFETY: `object` is a live object, borrowed with the GIL held.
    unsafe { pyo3::ffi::Py_REFCNT(object.as_ptr()) }
}

/// One object of a cached set, as it was when the set was made.
struct Mark {
    object: Py<PyAny>,
    refs: isize,
    header: Option<Header>,
}

/// A set of step objects (`T` holds them) and the marks that tell when it is free.
struct CachedSet<T> {
    value: T,
    marks: Vec<Mark>,
}

impl<T> CachedSet<T> {
    fn is_free(&self, py: Python<'_>) -> bool {
        self.marks.iter().all(|m| {
            let o = m.object.bind(py);
            refs(o) == m.refs
                && m.header
                    .is_none_or(|h| o.cast::<PyUntypedArray>().is_ok_and(|a| header(a) == h))
        })
    }
}

/// A set of step outputs that an [`OutputCache`] can keep and hand out again.
pub(crate) trait ReusableOutputs {
    /// Every object of the set that the caller can reach (arrays and dicts it hands out,
    /// directly or through copies of templates).
    fn objects(&self, py: Python<'_>) -> Vec<Py<PyAny>>;
}

/// The cached sets of one kind of step outputs (see the module docs).
pub(crate) struct OutputCache<T> {
    sets: Vec<CachedSet<T>>,
    /// The set a new one replaces when all are held.
    oldest: usize,
    /// Steps in a row that found no cached set free.
    misses: u32,
}

impl<T> Default for OutputCache<T> {
    fn default() -> Self {
        Self {
            sets: Vec::new(),
            oldest: 0,
            misses: 0,
        }
    }
}

/// A set taken from an [`OutputCache`]: a cached one (free, or new and cached from now on) or a
/// new one that is not cached.
pub(crate) enum Taken<'a, T> {
    Cached(&'a T),
    Fresh(T),
}

impl<T> Taken<'_, T> {
    /// The set.
    pub(crate) fn get(&self) -> &T {
        match self {
            Self::Cached(t) => t,
            Self::Fresh(t) => t,
        }
    }
}

impl<T: ReusableOutputs> OutputCache<T> {
    /// A free cached set, or a new one made by `make` (see [`OutputCache::make`]).
    pub(crate) fn take(
        &mut self,
        py: Python<'_>,
        make: impl FnOnce() -> crate::error::Result<T>,
    ) -> crate::error::Result<Taken<'_, T>> {
        match self.free_set(py) {
            Some(i) => Ok(Taken::Cached(self.set(i))),
            None => self.make(py, make),
        }
    }

    /// The index of a free cached set, if there is one (for [`OutputCache::set`]).
    pub(crate) fn free_set(&mut self, py: Python<'_>) -> Option<usize> {
        let i = self.sets.iter().position(|k| k.is_free(py))?;
        self.misses = 0;
        Some(i)
    }

    /// Cached set `i`.
    pub(crate) fn set(&self, i: usize) -> &T {
        &self.sets[i].value
    }

    /// A new set made by `make` when none is free: cached in place of the oldest, unless the
    /// last steps found none free either (see [`MISSES_BEFORE_FRESH`]).
    pub(crate) fn make(
        &mut self,
        py: Python<'_>,
        make: impl FnOnce() -> crate::error::Result<T>,
    ) -> crate::error::Result<Taken<'_, T>> {
        self.misses = self.misses.saturating_add(1);
        let value = make()?;
        if self.misses > MISSES_BEFORE_FRESH && self.misses % RETRY_EVERY != 0 {
            return Ok(Taken::Fresh(value));
        }
        let mut marks: Vec<Mark> = value
            .objects(py)
            .into_iter()
            .map(|object| Mark {
                header: object.bind(py).cast::<PyUntypedArray>().ok().map(header),
                object,
                refs: 0,
            })
            .collect();
        // Counted once every mark holds its object: the marks' references are the set's own.
        for m in &mut marks {
            m.refs = refs(m.object.bind(py));
        }
        let set = CachedSet { value, marks };
        let i = if self.sets.len() < CACHED_SETS {
            self.sets.push(set);
            self.sets.len() - 1
        } else {
            let i = self.oldest;
            self.sets[i] = set;
            self.oldest = (i + 1) % CACHED_SETS;
            i
        };
        Ok(Taken::Cached(&self.sets[i].value))
    }
}
