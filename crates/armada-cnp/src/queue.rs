//! A first-in first-out queue that keeps its oldest item inline, so the common case of a
//! machine with one message or event to hand out touches no heap memory of its own.

use std::collections::VecDeque;

#[derive(Debug, Clone)]
pub(crate) struct Queue<T> {
    head: Option<T>,
    rest: VecDeque<T>,
}

impl<T> Queue<T> {
    pub(crate) fn new() -> Queue<T> {
        Queue { head: None, rest: VecDeque::new() }
    }

    #[inline]
    pub(crate) fn push(&mut self, item: T) {
        if self.head.is_none() && self.rest.is_empty() {
            self.head = Some(item);
        } else {
            self.rest.push_back(item);
        }
    }

    #[inline]
    pub(crate) fn pop(&mut self) -> Option<T> {
        match self.head.take() {
            Some(x) => Some(x),
            None => self.rest.pop_front(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn items_come_out_in_the_order_they_went_in() {
        let mut q = Queue::new();
        q.push(1);
        q.push(2);
        assert_eq!(q.pop(), Some(1));
        q.push(3);
        assert_eq!(q.pop(), Some(2));
        q.push(4);
        assert_eq!((q.pop(), q.pop(), q.pop()), (Some(3), Some(4), None));
    }
}
