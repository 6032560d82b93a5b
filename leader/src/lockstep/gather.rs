//! Gathering every node's answer to one command: the one wait of the run loop, with its
//! deadline, the liveliness of the nodes and the blame when one stays silent.

use super::*;

impl Lockstep {
    /// [`Lockstep::collect`]'s loop.
    pub(super) fn gather(&mut self, slot: Slot) -> anyhow::Result<Vec<Body>> {
        let keys = Keys::new(self.run);
        let n = self.peers.len();
        let mut got: Vec<Option<Body>> = vec![None; n];
        // Nodes that failed waiting for a neighbour: whom, and what they said. The
        // coordinator waits a little longer than the nodes do, so that their reports
        // arrive first and the first to go silent is the one named.
        let mut waiting: Vec<Option<(u32, String)>> = vec![None; n];
        let mut settle: Option<Instant> = None;
        let deadline = net::deadline(self.step_timeout + REPORT_MARGIN);
        let step = slot.step;
        let mut quiet_since = Instant::now();
        while got.iter().any(Option::is_none) {
            let until = settle.map_or(deadline, |s| s.min(deadline));
            if Instant::now() >= until {
                return Err(self.blame(slot, &got, &waiting));
            }
            let wait_until = until.min(Instant::now() + Duration::from_millis(200));
            let (key, bytes) = match self.inbox.next(wait_until) {
                None => {
                    if quiet_since.elapsed() >= net::RESEND {
                        // The command or an answer may have been lost with a replaced
                        // link: the nodes drop a copy they have as a duplicate and
                        // answer a command they missed.
                        quiet_since = Instant::now();
                        self.resend();
                    }
                    let reported = |name: &str| {
                        self.peers
                            .iter()
                            .zip(&waiting)
                            .any(|(p, w)| p.name == name && w.is_some())
                    };
                    if let Some((name, status)) = self.children.exited_but(reported) {
                        return Err(UnitLost(format!(
                            "the node process of unit {name} exited ({status}) during step {step}"
                        ))
                        .into());
                    }
                    run::interrupt::check()?;
                    continue;
                }
                Some(Event::Liveliness { key, alive: false }) => {
                    match keys.index_of(&key).map(|i| i as usize) {
                        // A node that reported why it failed goes away next: expected.
                        Some(i) if i < n && waiting[i].is_some() => {}
                        Some(i) if i < n && key == keys.alive(i as u32) => {
                            // A spawned node whose process ended is gone for certain;
                            // any other is asked after again before it is given up.
                            let exited = self.children.running(&self.peers[i].name) == Some(false);
                            if !exited && !net::really_gone(&self.session, &key) {
                                self.inbox.drops().drop(
                                    DropKind::Liveliness,
                                    &key,
                                    "a token on a node's key went away, the node's is alive",
                                );
                            } else {
                                match self.last_words(i) {
                                    Some((reason, Some(k))) if (k as usize) < n => {
                                        waiting[i] = Some((k, reason));
                                        settle.get_or_insert(Instant::now() + SETTLE);
                                    }
                                    Some((reason, _)) => {
                                        anyhow::bail!("the {} failed: {reason}", self.who(i))
                                    }
                                    None if self.children.running(&self.peers[i].name)
                                        == Some(true) =>
                                    {
                                        return Err(UnitLost(format!(
                                            "the {} is frozen or unreachable: its transport lease expired during step {step}",
                                            self.who(i)
                                        ))
                                        .into())
                                    }
                                    None => {
                                        return Err(UnitLost(format!(
                                            "the {} went away during step {step}",
                                            self.who(i)
                                        ))
                                        .into())
                                    }
                                }
                            }
                        }
                        Some(_) => {
                            self.inbox
                                .drops()
                                .drop(DropKind::Liveliness, &key, "no such unit")
                        }
                        None => {}
                    }
                    continue;
                }
                Some(Event::Liveliness { .. }) => continue,
                Some(Event::Message { key, bytes }) => (key, bytes),
            };
            let Some(env) = self.inbox.accept(&key, &bytes, Some(self.run)) else {
                continue;
            };
            if key == self.control_key {
                self.check_command(&key, env, &bytes)?;
                continue;
            }
            let i = match (env.sender, keys.index_of(&key)) {
                (Sender::Unit(s), Some(k))
                    if s == k && self.up_keys.get(s as usize) == Some(&key) =>
                {
                    s as usize
                }
                _ => {
                    let detail =
                        format!("{} claiming to be from {:?}", env.body.kind(), env.sender);
                    self.inbox.drops().drop(DropKind::Sender, &key, &detail);
                    continue;
                }
            };
            match &env.body {
                Body::Failed {
                    reason,
                    waiting_on: Some(k),
                } if (*k as usize) < n && got[i].is_none() => {
                    waiting[i] = Some((*k, reason.clone()));
                    settle.get_or_insert(Instant::now() + SETTLE);
                    continue;
                }
                Body::Failed { reason, .. } => {
                    anyhow::bail!("the {} failed: {reason}", self.who(i))
                }
                _ => {}
            }
            let awaited: &[Slot] = if got[i].is_none() { &[slot] } else { &[] };
            let stream = &mut self.streams[i];
            match stream.judge_counted(env, &bytes, (awaited, &[]), self.inbox.drops(), &key) {
                Judged::Taken(env) => {
                    got[i] = Some(env.body);
                    quiet_since = Instant::now();
                }
                Judged::Later => {}
                Judged::Conflict(what) => return Err(self.forged(&what, &key, i)),
            }
        }
        Ok(got.into_iter().flatten().collect())
    }

    /// The error of a conflict on a unit's key: its result is not to be trusted.
    fn forged(&self, what: &str, key: &str, i: usize) -> anyhow::Error {
        run::Forged(format!(
            "{what} on {key}, both claiming to come from the {}: someone outside the run publishes on its keys (docs/security.md); nothing from that exchange was written",
            self.who(i)
        ))
        .into()
    }

    /// Judge every message that comes within `window` as [`Lockstep::gather`] does, with
    /// nothing awaited: a second, different copy of a message already taken is a
    /// forgery ([`run::Forged`]). A node that goes away meanwhile is lost.
    pub(super) fn settle_for(&mut self, window: Duration) -> anyhow::Result<()> {
        let keys = Keys::new(self.run);
        let until = Instant::now() + window;
        while let Some(event) = self.inbox.next(until) {
            let (key, bytes) = match event {
                Event::Message { key, bytes } => (key, bytes),
                Event::Liveliness { key, alive: false }
                    if keys.index_of(&key).is_some() && net::really_gone(&self.session, &key) =>
                {
                    return Err(UnitLost(format!("{key} went away before a checkpoint")).into())
                }
                Event::Liveliness { .. } => continue,
            };
            let Some(env) = self.inbox.accept(&key, &bytes, Some(self.run)) else {
                continue;
            };
            if key == self.control_key {
                self.check_command(&key, env, &bytes)?;
                continue;
            }
            let i = match (env.sender, keys.index_of(&key)) {
                (Sender::Unit(s), Some(k))
                    if s == k && self.up_keys.get(s as usize) == Some(&key) =>
                {
                    s as usize
                }
                _ => {
                    let detail =
                        format!("{} claiming to be from {:?}", env.body.kind(), env.sender);
                    self.inbox.drops().drop(DropKind::Sender, &key, &detail);
                    continue;
                }
            };
            if let Body::Failed { reason, .. } = &env.body {
                anyhow::bail!("the {} failed: {reason}", self.who(i))
            }
            let judged =
                self.streams[i].judge_counted(env, &bytes, (&[], &[]), self.inbox.drops(), &key);
            if let Judged::Conflict(what) = judged {
                return Err(self.forged(&what, &key, i));
            }
        }
        Ok(())
    }

    /// The error of a step that not every node answered: the first node to go silent is
    /// named, and those that failed waiting for it are described as waiting on it.
    pub(super) fn blame(
        &self,
        slot: Slot,
        got: &[Option<Body>],
        waiting: &[Option<(u32, String)>],
    ) -> anyhow::Error {
        let n = got.len();
        let silent: Vec<usize> = (0..n)
            .filter(|&i| got[i].is_none() && waiting[i].is_none())
            .collect();
        // Follow who waits on whom to a node that is not itself waiting.
        let root = |mut i: usize| {
            for _ in 0..n {
                match &waiting[i] {
                    Some((k, _)) => i = *k as usize,
                    None => break,
                }
            }
            i
        };
        // The roots of the reported waits; with no report, every silent node.
        let mut culprits: Vec<usize> = (0..n).filter(|&i| waiting[i].is_some()).map(root).collect();
        if culprits.is_empty() {
            culprits = silent;
        }
        culprits.sort_unstable();
        culprits.dedup();
        let names: Vec<String> = culprits.iter().map(|&i| self.who(i)).collect();
        let waiters: Vec<String> = (0..n)
            .filter_map(|i| {
                let (k, _) = waiting[i].as_ref()?;
                Some(format!(
                    "unit {i} ({}) waited for unit {k} in vain",
                    self.peers[i].name
                ))
            })
            .collect();
        let also = crate::clauses(&waiters, ", ");
        UnitLost(format!(
            "no {:?} for step {} within {:.1} s: the {} is frozen or unreachable{also}",
            slot.place,
            slot.step,
            self.step_timeout.as_secs_f64(),
            names.join(" and the ")
        ))
        .into()
    }

    /// The `Failed` that node `i` sent before it went away, if it is still in the queue
    /// (its token's withdrawal can overtake its last message).
    pub(super) fn last_words(&mut self, i: usize) -> Option<(String, Option<u32>)> {
        let until = Instant::now() + Duration::from_millis(100);
        while let Some(event) = self.inbox.next(until) {
            let Event::Message { key, bytes } = event else {
                continue;
            };
            if key != self.up_keys[i] {
                continue;
            }
            if let Some(Envelope {
                sender: Sender::Unit(s),
                body: Body::Failed { reason, waiting_on },
                ..
            }) = self.inbox.accept(&key, &bytes, Some(self.run))
            {
                if s as usize == i {
                    return Some((reason, waiting_on));
                }
            }
        }
        None
    }

    /// A message on the control key: our own command coming back, an old copy, or a
    /// forgery that the nodes may act on, which ends the run.
    pub(super) fn check_command(
        &mut self,
        key: &str,
        env: Envelope,
        bytes: &[u8],
    ) -> anyhow::Result<()> {
        let (kind, at) = (env.body.kind(), env.step);
        let forged = |what: String| {
            anyhow::anyhow!(
                "{what} on the control key {key} that this coordinator did not send: someone outside the run publishes on its keys (docs/security.md)"
            )
        };
        if let Body::Stop { reason } = &env.body {
            if self.sent.contains(env.slot(), bytes) {
                return Ok(());
            }
            return Err(forged(format!(
                "a message (stop, reason {reason:?}, step {at})"
            )));
        }
        match self.sent.judge(env, bytes, &[], &[]) {
            Verdict::Dropped(DropKind::Duplicate) => Ok(()),
            Verdict::Dropped(DropKind::Stale) => {
                self.inbox
                    .drops()
                    .drop(DropKind::Stale, key, &format!("{kind} for step {at}"));
                Ok(())
            }
            Verdict::Conflict { .. } | Verdict::Dropped(_) | Verdict::Held | Verdict::Take(_) => {
                Err(forged(format!("a message ({kind}, step {at})")))
            }
        }
    }
}
