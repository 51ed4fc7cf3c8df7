//! Which file of a replay comes next: name order, once or looping, and the end of a folder
//! that has nothing readable left in it.

/// What the replay does next.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// Try the file at this index.
    Show(usize),
    /// Every file was tried once (no looping): the replay is over.
    End,
    /// A whole pass over the files showed none of them: nothing in the folder can be shown.
    NothingShown,
}

/// The order of a replay over `len` files.
#[derive(Debug, Clone)]
pub struct Playlist {
    len: usize,
    next: usize,
    looping: bool,
    shown_this_pass: bool,
}

impl Playlist {
    /// A playlist over `len` files, once through or looping.
    pub fn new(len: usize, looping: bool) -> Self {
        Self { len, next: 0, looping, shown_this_pass: false }
    }

    /// The next step. After [`Step::End`] or [`Step::NothingShown`] it stays there.
    pub fn next_step(&mut self) -> Step {
        if self.next >= self.len {
            if !self.shown_this_pass {
                return Step::NothingShown;
            }
            if !self.looping {
                return Step::End;
            }
            self.next = 0;
            self.shown_this_pass = false;
        }
        let i = self.next;
        self.next += 1;
        Step::Show(i)
    }

    /// The file of the last [`Step::Show`] was shown.
    pub fn shown(&mut self) {
        self.shown_this_pass = true;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(p: &mut Playlist, unreadable: &[usize], steps: usize) -> Vec<Step> {
        (0..steps)
            .map(|_| {
                let s = p.next_step();
                if let Step::Show(i) = s {
                    if !unreadable.contains(&i) {
                        p.shown();
                    }
                }
                s
            })
            .collect()
    }

    #[test]
    fn once_through_in_order() {
        use Step::*;
        assert_eq!(run(&mut Playlist::new(3, false), &[], 5), [Show(0), Show(1), Show(2), End, End]);
    }

    #[test]
    fn looping_wraps_around() {
        use Step::*;
        assert_eq!(run(&mut Playlist::new(2, true), &[1], 5), [Show(0), Show(1), Show(0), Show(1), Show(0)]);
    }

    #[test]
    fn a_pass_with_nothing_readable_ends_it() {
        use Step::*;
        assert_eq!(run(&mut Playlist::new(2, true), &[0, 1], 4), [Show(0), Show(1), NothingShown, NothingShown]);
        assert_eq!(run(&mut Playlist::new(1, false), &[0], 2), [Show(0), NothingShown]);
        assert_eq!(Playlist::new(0, true).next_step(), NothingShown);
    }
}
