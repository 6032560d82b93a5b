//! Gathering every node's answer to one command: the one wait of the run loop, with its
//! deadline, the liveliness of the nodes and the blame when one stays silent.

use super::*;

/// One gathering in progress: the answers so far and who reported waiting on whom.
struct Gathering {
    slot: Slot,
    got: Vec<Option<Body>>,
    /// Nodes that failed waiting for a neighbour: whom, and what they said. The
    /// coordinator waits a little longer than the nodes do, so that their reports arrive
    /// first and the first to go silent is the one named.
    waiting: Vec<Option<(u32, String)>>,
    /// Once a node reported, the others get [`SETTLE`] to report too.
    settle: Option<Instant>,
    deadline: Instant,
    quiet_since: Instant,
}

impl Gathering {
    fn new(slot: Slot, n: usize, deadline: Instant) -> Self {
        Self {
            slot,
            got: vec![None; n],
            waiting: vec![None; n],
            settle: None,
            deadline,
            quiet_since: Instant::now(),
        }
    }

    fn complete(&self) -> bool {
        self.got.iter().all(Option::is_some)
    }

    /// When the gathering gives up: the deadline, or sooner once a node reported.
    fn until(&self) -> Instant {
        self.settle.map_or(self.deadline, |s| s.min(self.deadline))
    }

    /// Node `i` reported that it waited for node `k` in vain.
    fn waits(&mut self, i: usize, k: u32, reason: String) {
        self.waiting[i] = Some((k, reason));
        self.settle.get_or_insert(Instant::now() + SETTLE);
    }
}

impl Lockstep {
    /// [`Lockstep::collect`]'s loop.
    pub(super) fn gather(&mut self, slot: Slot) -> anyhow::Result<Vec<Body>> {
        let deadline = net::deadline(self.step_timeout + REPORT_MARGIN);
        let mut g = Gathering::new(slot, self.peers.len(), deadline);
        while !g.complete() {
            let until = g.until();
            if Instant::now() >= until {
                return Err(self.blame(slot, &g.got, &g.waiting));
            }
            if g.quiet_since.elapsed() >= net::RESEND {
                // The command or an answer may have been lost with a replaced link: the
                // nodes drop a copy they have as a duplicate and answer a command they
                // missed. Whatever else comes meanwhile (duplicates, drops) does not
                // count as an answer.
                g.quiet_since = Instant::now();
                self.resend();
            }
            let wait_until = until.min(Instant::now() + Duration::from_millis(200));
            match self.inbox.next(wait_until) {
                None => self.quiet(&mut g)?,
                Some(Event::Liveliness { key, alive: false }) => self.gone(&mut g, &key)?,
                Some(Event::Liveliness { .. }) => {}
                Some(Event::Message { key, bytes }) => self.answer(&mut g, &key, &bytes)?,
            }
        }
        Ok(g.got.into_iter().flatten().collect())
    }

    /// Nothing came for a while: check the node processes and the user's interrupt.
    fn quiet(&mut self, g: &mut Gathering) -> anyhow::Result<()> {
        let reported = |name: &str| {
            self.peers
                .iter()
                .zip(&g.waiting)
                .any(|(p, w)| p.name == name && w.is_some())
        };
        if let Some((name, status)) = self.children.exited_but(reported) {
            return Err(UnitLost(format!(
                "the node process of unit {name} exited ({status}) during step {}",
                g.slot.step
            ))
            .into());
        }
        run::interrupt::check()
    }

    /// A liveliness token went away: a node that reported goes away next, a token that
    /// is not a node's own is dropped, and a node that is really gone is lost.
    fn gone(&mut self, g: &mut Gathering, key: &str) -> anyhow::Result<()> {
        let keys = Keys::new(self.run);
        let n = self.peers.len();
        match keys.index_of(key).map(|i| i as usize) {
            // A node that reported why it failed goes away next: expected.
            Some(i) if i < n && g.waiting[i].is_some() => Ok(()),
            Some(i) if i < n && key == keys.alive(i as u32) => {
                // A spawned node whose process ended is gone for certain; any other is
                // asked after again before it is given up.
                let exited = self.children.running(&self.peers[i].name) == Some(false);
                if !exited && !net::really_gone(&self.session, key) {
                    self.inbox.drops().drop(
                        DropKind::Liveliness,
                        key,
                        "a token on a node's key went away, the node's is alive",
                    );
                    return Ok(());
                }
                self.lost(g, i)
            }
            Some(_) => {
                self.inbox
                    .drops()
                    .drop(DropKind::Liveliness, key, "no such unit");
                Ok(())
            }
            None => Ok(()),
        }
    }

    /// Node `i` went away: what it said last decides whether it waited on another, failed
    /// on its own, froze or vanished.
    fn lost(&mut self, g: &mut Gathering, i: usize) -> anyhow::Result<()> {
        let step = g.slot.step;
        match self.last_words(i) {
            Some((reason, Some(k))) if (k as usize) < self.peers.len() => {
                g.waits(i, k, reason);
                Ok(())
            }
            Some((reason, _)) => anyhow::bail!("the {} failed: {reason}", self.who(i)),
            None if self.children.running(&self.peers[i].name) == Some(true) => {
                Err(UnitLost(format!(
                    "the {} is frozen or unreachable: its transport lease expired during step {step}",
                    self.who(i)
                ))
                .into())
            }
            None => Err(UnitLost(format!(
                "the {} went away during step {step}",
                self.who(i)
            ))
            .into()),
        }
    }

    /// A message came: a command of ours coming back, a node's failure, or its answer.
    fn answer(&mut self, g: &mut Gathering, key: &str, bytes: &[u8]) -> anyhow::Result<()> {
        let Some(env) = self.inbox.accept(key, bytes, Some(self.run)) else {
            return Ok(());
        };
        if key == self.control_key {
            return self.check_command(key, env, bytes);
        }
        let Some(i) = self.sender_of(key, &env) else {
            return Ok(());
        };
        match &env.body {
            Body::Failed {
                reason,
                waiting_on: Some(k),
            } if (*k as usize) < g.got.len() && g.got[i].is_none() => {
                g.waits(i, *k, reason.clone());
                return Ok(());
            }
            Body::Failed { reason, .. } => {
                anyhow::bail!("the {} failed: {reason}", self.who(i))
            }
            _ => {}
        }
        let awaited: &[Slot] = if g.got[i].is_none() { &[g.slot] } else { &[] };
        let stream = &mut self.streams[i];
        match stream.judge_counted(env, bytes, (awaited, &[]), self.inbox.drops(), key) {
            Judged::Taken(env) => {
                g.got[i] = Some(env.body);
                g.quiet_since = Instant::now();
            }
            Judged::Later => {}
            Judged::Conflict(what) => return Err(self.forged(&what, key, i)),
        }
        Ok(())
    }

    /// The unit a message on a unit's key comes from, if its sender is that key's unit;
    /// anything else is dropped and counted.
    fn sender_of(&mut self, key: &str, env: &Envelope) -> Option<usize> {
        let keys = Keys::new(self.run);
        match (env.sender, keys.index_of(key)) {
            (Sender::Unit(s), Some(k))
                if s == k && self.up_keys.get(s as usize).map(String::as_str) == Some(key) =>
            {
                Some(s as usize)
            }
            _ => {
                let detail = format!("{} claiming to be from {:?}", env.body.kind(), env.sender);
                self.inbox.drops().drop(DropKind::Sender, key, &detail);
                None
            }
        }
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
            let Some(i) = self.sender_of(&key, &env) else {
                continue;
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
