//! One way to watch a long computation and to stop it: a [`Control`] is asked
//! [`cancelled`](Control::cancelled) between units of work (an iteration of (44), a
//! predictor–corrector step, a simulated sample) and shown every result as it is computed
//! ([`observe`](Control::observe)).
//!
//! `&mut ()` is the control that never cancels and watches nothing; [`Hooks`] builds one from
//! two closures ([`observe`], [`cancel_when`], [`Hooks::new`]).

/// Progress observer and cancellation flag of a computation producing points of type `P`.
pub trait Control<P> {
    /// `true` once the computation should stop (asked between units of work).
    fn cancelled(&self) -> bool {
        false
    }
    /// Called on every result as soon as it is computed.
    fn observe(&mut self, _point: &P) {}
}

/// Never cancels, observes nothing.
impl<P> Control<P> for () {}

/// A control made of an observer closure `O` and a cancellation closure `C`.
pub struct Hooks<O, C> {
    observer: O,
    cancel: C,
}

impl<O, C> Hooks<O, C> {
    /// `observer` sees every point, `cancel` is asked between units of work.
    pub fn new(observer: O, cancel: C) -> Self {
        Self { observer, cancel }
    }
}

impl<P, O: FnMut(&P), C: Fn() -> bool> Control<P> for Hooks<O, C> {
    fn cancelled(&self) -> bool {
        (self.cancel)()
    }
    fn observe(&mut self, point: &P) {
        (self.observer)(point)
    }
}

/// A control that only observes.
pub fn observe<P, O: FnMut(&P)>(observer: O) -> Hooks<O, fn() -> bool> {
    Hooks::new(observer, never)
}

/// A control that only cancels, when `cancel()` says so.
pub fn cancel_when<P, C: Fn() -> bool>(cancel: C) -> Hooks<fn(&P), C> {
    Hooks::new(ignore::<P>, cancel)
}

fn never() -> bool {
    false
}

fn ignore<P>(_: &P) {}

/// The cancellation of another control (watching points of type `Q`), for a
/// sub-computation whose points the caller does not watch (the short start-up sweep of the
/// continuation, for instance).
pub struct CancelOf<'a, Q, C: ?Sized>(&'a C, std::marker::PhantomData<fn(&Q)>);

impl<'a, Q, C: Control<Q> + ?Sized> CancelOf<'a, Q, C> {
    /// Asks `control` whether to stop, shows it nothing.
    pub fn new(control: &'a C) -> Self {
        Self(control, std::marker::PhantomData)
    }
}

impl<P, Q, C: Control<Q> + ?Sized> Control<P> for CancelOf<'_, Q, C> {
    fn cancelled(&self) -> bool {
        self.0.cancelled()
    }
}
