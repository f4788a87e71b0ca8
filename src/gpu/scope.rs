//! Error scopes popped without a wait.
//!
//! Native wgpu validates on the calling thread, so a popped scope's future is
//! ready at once and [`pop_now`] reads it there: no GPU work is waited for. A
//! browser answers a pop only after a round trip to its GPU process, and a page
//! cannot block its thread on it. There the answer is awaited on the page's
//! event loop and kept ([`take_late`]); the first renderer call that checks the
//! device after it arrived (usually the next frame's `prepare`, possibly later)
//! returns it as `Error::Gpu` with the context "a call before this one". The list
//! is the page's thread's, not a device's: with several renderers, whichever
//! checks first reports it.

/// The scope's error where it is known now; on the web, always `None` (the
/// error, if any, is kept for [`take_late`]).
pub(crate) fn pop_now(scope: wgpu::ErrorScopeGuard) -> Option<wgpu::Error> {
    #[cfg(not(target_arch = "wasm32"))]
    {
        pollster::block_on(scope.pop())
    }
    #[cfg(target_arch = "wasm32")]
    {
        let answer = scope.pop();
        wasm_bindgen_futures::spawn_local(async move {
            if let Some(e) = answer.await {
                LATE.with(|late| late.borrow_mut().push(e.to_string()));
            }
        });
        None
    }
}

#[cfg(target_arch = "wasm32")]
thread_local! {
    /// Errors the browser reported after their call returned (the page has one thread).
    static LATE: std::cell::RefCell<Vec<String>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// The errors that arrived since the last call, joined; `None` natively.
pub(crate) fn take_late() -> Option<String> {
    #[cfg(target_arch = "wasm32")]
    {
        let all = LATE.with(|late| std::mem::take(&mut *late.borrow_mut()));
        (!all.is_empty()).then(|| all.join("; "))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        None
    }
}
