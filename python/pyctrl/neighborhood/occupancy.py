# SPDX-License-Identifier: BSD-3-Clause
"""Stochastic occupants of the neighbourhood: presence, household electricity and hot-water draws.

Written from the facts in the shared reference (the StROBe approach of Baetens & Saelens,
Jordan & Vajen's tap events); no code of theirs is used.

Presence
    Every person follows a Markov chain over three states, ACTIVE (at home, awake), ASLEEP
    (at home) and ABSENT, in 10-minute slots.  Each occupant type has a target probability of
    each state for every slot of a weekday and of a weekend day (:data:`TYPES`, built from
    wake-up, bedtime, leave and return times with a spread).  The transition matrix of the step
    from slot j to j+1 is

        P_j = LAMBDA * M_j + (1 - LAMBDA) * 1 pi_{j+1}^T

    where M_j moves the least probability needed to turn pi_j into pi_{j+1} (states that
    shrink keep the fraction pi_{j+1}/pi_j of their members and pass the rest to the states
    that grow) and the second term re-draws a person from pi_{j+1}.  Both terms map pi_j onto
    pi_{j+1}, so the chain reproduces the target profile exactly on average; LAMBDA sets how
    long a state lasts.  The chain is simulated by survival-time draws: on entering a state a
    person draws how many slots it stays from the state's exit hazards h_j = 1 - P_j[s, s]
    (inverse transform of the survival function), then the next state from the off-diagonal
    row of P at the slot where it leaves.

Household electricity (activity-driven)
    Always on: standby (30-90 W per dwelling) and cold appliances (a fridge cycling
    110 W, 20 min on in 50; a freezer, owned by 60 %, 90 W, 20 in 60).  Per active person:
    media/ICT 80 W.  Lighting while someone is active and daylight is low (global horizontal
    below 200 W/m2, full below 50 W/m2): 110 W plus 50 W per further active person.
    Events placed in slots where someone is active, weighted by time of day: breakfast
    (2 kW, 4 min), lunch (1.5 kW, 20 min), dinner (2.5 kW, 30-50 min), washing machine
    (2 kW for 15 min then 250 W for 75 min), dishwasher (owned by 70 %: 2 kW for 25 min
    then 150 W for 65 min), tumble dryer (owned by 50 %: 2.5 kW for 60 min after a wash),
    vacuum cleaner/iron (1.2 kW, 30 min).

Hot water
    Tap events at 45 degC after the mixing valve, per person while active: short 1 l/min for
    1 min (5 a day), medium 6 l/min for 1 min (3 a day), shower 8 l/min for 5 min (0.7 a
    day), bath 14 l/min for 10 min (0.1 a day).  That is 65 l/day at 45 degC, which with
    cold water at 10 degC is 65 * 35/50 = 45.5 l/day at 60 degC (the reference's 45 l).

Internal gains
    80 W per active and 60 W per sleeping person, plus 80 % of the household electricity
    (the rest leaves with hot water to the drain, through the ventilation, or outdoors).

All randomness comes from one numpy Generator per component, spawned from the seed, so the
same seed gives the same households and profiles, bit for bit.
"""
import math
from dataclasses import dataclass

import numpy as np

from .periods import DAY_S, YEAR_DAYS, weekday_of_day

SLOT_MIN = 10
SLOTS_PER_DAY = 24 * 60 // SLOT_MIN
ACTIVE, ASLEEP, ABSENT = 0, 1, 2
STATE_NAMES = ("active", "asleep", "absent")
LAMBDA = 0.9
T_SET_PRESENT = 20.0
T_SET_ABSENT = 16.0
T_COLD = 10.0
T_TAP = 45.0
T_STORE_REF = 60.0


@dataclass(frozen=True)
class Day:
    """One day of an occupant type, hours of day (bed may pass 24: 24.5 is 00:30)."""

    wake: float
    wake_sd: float
    bed: float
    bed_sd: float
    leave: float = 0.0
    leave_sd: float = 1.0
    back: float = 0.0
    back_sd: float = 1.0
    p_out: float = 0.0     # probability of the long absence (work, school, outing)
    errand: float = 0.05   # extra probability of being out while awake


@dataclass(frozen=True)
class OccupantType:
    number: int
    name: str
    weekday: Day
    weekend: Day
    persons: tuple         # possible household sizes
    persons_p: tuple       # their probabilities


#: The four occupant types, numbered 1..4 as scenario.json's "occupant_type".
TYPES = (
    OccupantType(1, "working couple", Day(6.5, 0.5, 23.0, 0.75, 7.75, 0.5, 18.0, 1.0, 0.9),
                 Day(8.5, 1.0, 23.75, 1.0, 13.5, 1.5, 17.0, 1.5, 0.45), (2,), (1.0,)),
    OccupantType(2, "family with children", Day(6.75, 0.4, 22.5, 1.0, 8.25, 0.4, 16.5, 1.0, 0.8),
                 Day(8.0, 0.75, 22.75, 1.0, 10.0, 1.0, 12.5, 1.0, 0.4), (3, 4, 5), (0.35, 0.45, 0.2)),
    OccupantType(3, "part-time worker", Day(7.0, 0.5, 22.75, 0.75, 8.5, 0.5, 13.0, 1.0, 0.7, 0.08),
                 Day(8.25, 1.0, 23.25, 1.0, 14.0, 1.5, 17.0, 1.5, 0.35), (1, 2), (0.4, 0.6)),
    OccupantType(4, "retired", Day(7.5, 0.75, 22.25, 0.75, 10.0, 0.75, 12.0, 0.75, 0.4, 0.08),
                 Day(7.75, 0.75, 22.25, 0.75, 14.5, 1.0, 17.0, 1.0, 0.3, 0.08), (1, 2), (0.45, 0.55)),
)


def _phi(x):
    return 0.5 * (1.0 + np.vectorize(math.erf)(np.asarray(x, float) / math.sqrt(2.0)))


def day_profile(day):
    """Target state probabilities of one day: array (144 slots, 3 states), rows summing to 1."""
    t = (np.arange(SLOTS_PER_DAY) + 0.5) * SLOT_MIN / 60.0
    # Asleep: before waking up (if last night's bedtime, bed - 24, has passed) or after bedtime.
    asleep = (_phi((day.wake - t) / day.wake_sd) * _phi((t + 24.0 - day.bed) / day.bed_sd)
              + _phi((t - day.bed) / day.bed_sd))
    asleep = np.clip(asleep, 0.0, 1.0)
    awake = 1.0 - asleep
    out = day.p_out * np.clip(_phi((t - day.leave) / day.leave_sd) - _phi((t - day.back) / day.back_sd), 0, 1)
    absent = awake * np.clip(out + day.errand, 0.0, 0.95)
    pi = np.stack([awake - absent, asleep, absent], axis=1)
    pi = np.maximum(pi, 0.005)  # every state stays reachable: the chain divides by pi
    return pi / pi.sum(axis=1, keepdims=True)


def year_profile(occupant_type, n_days=YEAR_DAYS):
    """Target probabilities for every slot of the year: (n_days*144, 3)."""
    week = day_profile(occupant_type.weekday)
    weekend = day_profile(occupant_type.weekend)
    days = [weekend if weekday_of_day(d) >= 5 else week for d in range(n_days)]
    return np.concatenate(days, axis=0)


def transition_matrices(pi):
    """P_j for j = 0..K-2 mapping pi[j] onto pi[j+1] (see the module docstring): (K-1, 3, 3)."""
    a, b = pi[:-1], pi[1:]
    keep = np.minimum(1.0, b / a)
    growth = np.maximum(b - a, 0.0)
    total = growth.sum(axis=1, keepdims=True)
    share = np.divide(growth, total, out=np.zeros_like(growth), where=total > 0)
    minimal = (1.0 - keep)[:, :, None] * share[:, None, :]
    idx = np.arange(3)
    minimal[:, idx, idx] += keep
    return LAMBDA * minimal + (1.0 - LAMBDA) * b[:, None, :]


def simulate_occupancy(rng, person_types, n_days=YEAR_DAYS):
    """States of every person in every slot: int8 array (persons, n_days*144).

    person_types: occupant type number (1..4) of each person.
    """
    person_types = np.asarray(person_types, int)
    n = len(person_types)
    K = n_days * SLOTS_PER_DAY
    pis = np.stack([year_profile(t, n_days) for t in TYPES])         # (4, K, 3)
    P = np.stack([transition_matrices(p) for p in pis])                # (4, K-1, 3, 3)
    diag = np.clip(np.diagonal(P, axis1=2, axis2=3), 0.0, 1.0 - 1e-12)  # (4, K-1, 3) stay probs
    # Cumulative hazard C[type, state, m] = -sum_{j<m} log(1 - h_j): the survival time from
    # slot k is the first m with C[m] - C[k] > -log(U).
    C = np.zeros((len(TYPES), 3, K))
    C[:, :, 1:] = np.cumsum(-np.log(diag), axis=1).transpose(0, 2, 1)
    span = C.max() + 1.0
    groups = len(TYPES) * 3
    # One sorted array for all (type, state) groups, so one searchsorted serves everyone.
    flat = (C.reshape(groups, K) + np.arange(groups)[:, None] * span).ravel()

    ti = person_types - 1
    first = pis[ti, 0]                                                  # (n, 3)
    state = (rng.random(n)[:, None] > np.cumsum(first, axis=1)[:, :2]).sum(axis=1)
    changes_p, changes_t, changes_s = [np.arange(n)], [np.zeros(n, int)], [state.copy()]
    who = np.arange(n)
    t = np.zeros(n, int)
    while who.size:
        g = ti[who] * 3 + state[who]
        u = 1.0 - rng.random(who.size)                                  # (0, 1]
        target = flat[g * K + t[who]] - np.log(u)
        m = np.searchsorted(flat, target, side="right") - g * K         # slot of the change
        alive = m < K
        who, m, g = who[alive], m[alive], g[alive]
        if not who.size:
            break
        row = P[ti[who], m - 1, state[who]].copy()                      # leave at step m-1 -> m
        row[np.arange(who.size), state[who]] = 0.0
        cum = np.cumsum(row, axis=1)
        draw = rng.random(who.size) * cum[:, -1]
        new = np.minimum((draw[:, None] > cum[:, :2]).sum(axis=1), 2)
        state[who] = new
        t[who] = m
        changes_p.append(who.copy())
        changes_t.append(m.copy())
        changes_s.append(new.copy())
    marks = np.full((n, K), -1, np.int8)
    marks[np.concatenate(changes_p), np.concatenate(changes_t)] = np.concatenate(changes_s)
    # Forward fill: each slot takes the state of the last change at or before it.
    last = np.where(marks >= 0, np.arange(K, dtype=np.int32)[None, :], 0)
    np.maximum.accumulate(last, axis=1, out=last)
    return np.take_along_axis(marks, last, axis=1)


def _hour_weights(spec):
    """{(from_h, to_h): weight, ...} with default 0 -> weights of the 144 slots of a day."""
    w = np.zeros(SLOTS_PER_DAY)
    h = (np.arange(SLOTS_PER_DAY) + 0.5) * SLOT_MIN / 60.0
    for (lo, hi), value in spec.items():
        w[(h >= lo) & (h < hi)] = value
    return w


@dataclass(frozen=True)
class EventKind:
    """A kind of event: ``phases`` ((minutes, value), ...) run one after the other."""

    name: str
    weights: tuple          # ((from_h, to_h), weight) pairs
    phases: tuple


# Electric appliance events of a dwelling (value: W).
BREAKFAST = EventKind("breakfast", (((5.5, 10), 1.0),), ((4, 2000.0),))
LUNCH = EventKind("lunch", (((11.5, 14), 1.0),), ((20, 1500.0),))
DINNER = EventKind("dinner", (((17, 20.5), 1.0),), ((40, 2500.0),))   # duration drawn 30..50
WASHER = EventKind("washing machine", (((8, 21), 1.0),), ((15, 2000.0), (75, 250.0)))
DISHWASHER = EventKind("dishwasher", (((12.5, 15), 1.0), ((19, 23), 2.0)), ((25, 2000.0), (65, 150.0)))
DRYER = EventKind("tumble dryer", (((9, 22), 1.0),), ((60, 2500.0),))
VACUUM = EventKind("vacuum/iron", (((9, 20), 1.0),), ((30, 1200.0),))

# Hot-water tap events of a person (value: l/min at 45 degC), Jordan & Vajen's four kinds.
SHORT = EventKind("short", (((0, 24), 1.0), ((6.5, 9), 2.0), ((12, 14), 2.0), ((17, 21), 2.0)), ((1, 1.0),))
MEDIUM = EventKind("medium", (((0, 24), 1.0), ((6.5, 9), 2.0), ((12, 14), 2.0), ((17, 21), 2.0)), ((1, 6.0),))
SHOWER = EventKind("shower", (((0, 24), 0.3), ((6, 9.5), 3.0), ((19, 23), 1.5)), ((5, 8.0),))
BATH = EventKind("bath", (((0, 24), 0.2), ((18, 22), 3.0)), ((10, 14.0),))

#: Highest hot-water flow a dwelling draws at once (l/min at 45 degC): a shower and a tap.
DHW_MAX_LPM = 14.0

#: Mean tap events per person and day.
DHW_PER_DAY = ((SHORT, 5.0), (MEDIUM, 3.0), (SHOWER, 0.7), (BATH, 0.1))


def _place(rng, eligible, weights, counts):
    """Draw the slot of each event.

    eligible: bool (rows, days, 144), where an event may start; weights: (144,) by time of
    day; counts: int (rows, days).  Returns (row, absolute slot) of every placed event; days
    without an eligible slot get none.
    """
    rows, days, _ = eligible.shape
    w = (eligible * weights[None, None, :]).reshape(rows * days, SLOTS_PER_DAY)
    total = w.sum(axis=1)
    counts = np.where(total > 0, counts.ravel(), 0)
    cell = np.repeat(np.arange(rows * days), counts)
    cum = np.cumsum(w, axis=1)
    cum = np.divide(cum, total[:, None], out=np.ones_like(cum), where=total[:, None] > 0)
    flat = (cum + np.arange(rows * days)[:, None]).ravel()
    pos = np.searchsorted(flat, cell + rng.random(cell.size), side="right")
    slot = np.clip(pos - cell * SLOTS_PER_DAY, 0, SLOTS_PER_DAY - 1)
    row, day = np.divmod(cell, days)
    return row, day * SLOTS_PER_DAY + slot


@dataclass
class Events:
    """Rectangular pulses: ``row`` (dwelling), ``start`` and ``duration`` (minutes), ``value``."""

    row: np.ndarray
    start: np.ndarray
    duration: np.ndarray
    value: np.ndarray

    @classmethod
    def concat(cls, parts):
        parts = list(parts)
        if not parts:
            z = np.zeros(0)
            return cls(z.astype(int), z.astype(int), z.astype(int), z)
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("row", "start", "duration", "value")))

    def totals(self, rows):
        """Sum of value x minutes per row."""
        return np.bincount(self.row, self.value * self.duration, minlength=rows)

    def render(self, rows, m0, m1):
        """Per-minute sum of the pulses over minutes [m0, m1): (rows, m1 - m0)."""
        n = m1 - m0
        diff = np.zeros((rows, n + 1))
        a = np.clip(self.start - m0, 0, n)
        b = np.clip(self.start + self.duration - m0, 0, n)
        hit = b > a
        np.add.at(diff, (self.row[hit], a[hit]), self.value[hit])
        np.add.at(diff, (self.row[hit], b[hit]), -self.value[hit])
        return np.cumsum(diff, axis=1)[:, :n]


def _events(rng, kind, row, slot, duration=None):
    """Expand placed events into their phases, starting at a random minute of the slot."""
    start = slot * SLOT_MIN + rng.integers(0, SLOT_MIN, slot.size)
    parts = []
    offset = np.zeros(slot.size, int)
    for k, (minutes, value) in enumerate(kind.phases):
        d = np.full(slot.size, minutes) if (duration is None or k) else duration
        parts.append(Events(row, start + offset, d, np.full(slot.size, float(value))))
        offset = offset + d
    return Events.concat(parts)


@dataclass
class Households:
    """The dwellings' occupants and appliances (arrays of one entry per dwelling)."""

    occupant_type: np.ndarray
    persons: np.ndarray
    standby_w: np.ndarray
    fridge_phase: np.ndarray
    freezer: np.ndarray
    freezer_phase: np.ndarray
    dishwasher: np.ndarray
    dryer: np.ndarray

    @property
    def n(self):
        return len(self.persons)

    def person_dwelling(self):
        return np.repeat(np.arange(self.n), self.persons)


def draw_households(rng, n):
    """Draw n households: the four types in equal shares (shuffled), then their size and appliances."""
    types = rng.permutation(np.arange(n) % len(TYPES)) + 1
    persons = np.array([rng.choice(TYPES[t - 1].persons, p=TYPES[t - 1].persons_p) for t in types])
    return Households(
        occupant_type=types, persons=persons,
        standby_w=rng.uniform(30.0, 90.0, n),
        fridge_phase=rng.integers(0, 50, n), freezer=rng.random(n) < 0.6,
        freezer_phase=rng.integers(0, 60, n),
        dishwasher=rng.random(n) < 0.7, dryer=rng.random(n) < 0.5)


class Occupants:
    """A year of occupants for a set of households: presence, electric and hot-water events.

    Built once for the whole year (so the yearly totals that size the PV and the window a
    scenario writes come from the same realisation); :meth:`render` gives minute profiles
    of any window.

    Parameters
    ----------
    seed : int
        Seed of everything random here.
    n : int
        Number of dwellings.
    ghi_slot : array of 365*144 floats
        Global horizontal irradiance (W/m2) of each 10-minute slot, for the lighting.
    """

    def __init__(self, seed, n, ghi_slot):
        streams = np.random.SeedSequence([int(seed), 5]).spawn(4)
        rng_house, rng_occ, rng_el, rng_dhw = (np.random.default_rng(s) for s in streams)
        self.n = n
        self.households = h = draw_households(rng_house, n)
        self.person_dwelling = pd_ = h.person_dwelling()
        self.states = simulate_occupancy(rng_occ, h.occupant_type[pd_])
        K = self.states.shape[1]
        self.n_days = K // SLOTS_PER_DAY
        active = self.states == ACTIVE
        asleep = self.states == ASLEEP
        self.n_active = np.zeros((n, K), np.int16)
        self.n_asleep = np.zeros((n, K), np.int16)
        np.add.at(self.n_active, pd_, active)
        np.add.at(self.n_asleep, pd_, asleep)
        # Slot loads that follow the activity (media, lighting), W.
        dark = np.clip((200.0 - np.asarray(ghi_slot)[:K]) / 150.0, 0.0, 1.0)
        na = self.n_active.astype(float)
        self.slot_load = 80.0 * na + np.where(na > 0, 110.0 + 50.0 * np.maximum(na - 1, 0), 0.0) * dark
        self.electric = self._electric(rng_el)
        self.dhw = self._dhw(rng_dhw, active)

    def _electric(self, rng):
        h = self.households
        days = self.n_days
        home = (self.n_active > 0).reshape(self.n, days, SLOTS_PER_DAY)
        weekend = np.array([weekday_of_day(d) >= 5 for d in range(days)])
        ones = np.ones((self.n, days))
        p = h.persons[:, None] * ones
        parts = []

        def add(kind, mean, eligible=home, duration=None):
            counts = rng.poisson(np.broadcast_to(mean, (self.n, days)))
            row, slot = _place(rng, eligible, _hour_weights(dict(kind.weights)), counts)
            d = None if duration is None else duration(row.size)
            parts.append(_events(rng, kind, row, slot, d))
            return row, slot

        add(BREAKFAST, 0.9 * ones)
        add(LUNCH, np.where(weekend, 0.7, 0.3)[None, :] * ones)
        add(DINNER, 0.9 * ones, duration=lambda k: rng.integers(30, 51, k))
        wash_row, wash_slot = add(WASHER, (1.0 + 0.9 * p) / 7.0)
        add(DISHWASHER, h.dishwasher[:, None] * (0.3 + 0.15 * p))
        add(VACUUM, 0.3 * ones)
        # The dryer follows 60 % of the washes of the households owning one, 90 min later.
        follow = h.dryer[wash_row] & (rng.random(wash_row.size) < 0.6)
        parts.append(_events(rng, DRYER, wash_row[follow], wash_slot[follow] + 9))
        return Events.concat(parts)

    def _dhw(self, rng, active):
        n_p = len(self.person_dwelling)
        days = self.n_days
        eligible = active.reshape(n_p, days, SLOTS_PER_DAY)
        parts = []
        for kind, per_day in DHW_PER_DAY:
            counts = rng.poisson(per_day, (n_p, days))
            person, slot = _place(rng, eligible, _hour_weights(dict(kind.weights)), counts)
            parts.append(_events(rng, kind, self.person_dwelling[person], slot))
        return Events.concat(parts)

    # ------------------------------------------------------------ totals
    def cold_appliance_w(self, minutes):
        """Fridge and freezer power (W) at the given minutes of the year: (n, len(minutes))."""
        h = self.households
        m = np.asarray(minutes)[None, :]
        fridge = ((m + h.fridge_phase[:, None]) % 50 < 20) * 110.0
        freezer = (((m + h.freezer_phase[:, None]) % 60 < 20) * 90.0) * h.freezer[:, None]
        return fridge + freezer

    def annual_household_kwh(self):
        """Household electricity of the year per dwelling (kWh)."""
        h = self.households
        minutes = self.n_days * 1440
        cold_w = 110.0 * 20 / 50 + h.freezer * 90.0 * 20 / 60
        base = (h.standby_w + cold_w) * minutes / 60.0
        slot = self.slot_load.sum(axis=1) * SLOT_MIN / 60.0
        events = self.electric.totals(self.n) / 60.0
        return (base + slot + events) / 1000.0

    def annual_dhw_litres(self):
        """Hot water drawn at 45 degC over the year per dwelling (l)."""
        return self.dhw.totals(self.n)

    # ------------------------------------------------------------ window
    def render(self, start_s, stop_s):
        """Minute profiles over [start_s, stop_s) (whole minutes of the year), each (n, minutes):

        ``P_load`` (W), ``dhw`` (l/min at 45 degC), ``T_set`` (degC), ``Q_int`` (W),
        ``n_active`` and ``n_asleep`` (persons).
        """
        m0, m1 = int(round(start_s / 60.0)), int(round(stop_s / 60.0))
        if not 0 <= m0 < m1 <= self.n_days * 1440:
            raise ValueError(f"window [{start_s}, {stop_s}) s is not inside the simulated year")
        minutes = np.arange(m0, m1)
        slot = minutes // SLOT_MIN
        h = self.households
        load = (h.standby_w[:, None] + self.cold_appliance_w(minutes) + self.slot_load[:, slot]
                + self.electric.render(self.n, m0, m1))
        na = self.n_active[:, slot]
        ns = self.n_asleep[:, slot]
        return {
            "P_load": load,
            # Overlapping taps of several persons add up, but a dwelling's hot-water
            # installation delivers at most DHW_MAX_LPM at once (two baths together
            # would otherwise draw 28 l/min and empty a 0.3 m3 tank in minutes).
            "dhw": np.minimum(self.dhw.render(self.n, m0, m1), DHW_MAX_LPM),
            "T_set": np.where(na > 0, T_SET_PRESENT, T_SET_ABSENT),
            "Q_int": 80.0 * na + 60.0 * ns + 0.8 * load,
            "n_active": na,
            "n_asleep": ns,
        }


def litres_at_60(litres_at_45):
    """Tap volume at 45 degC -> the volume of 60 degC water it takes, with cold water at 10 degC."""
    return np.asarray(litres_at_45) * (T_TAP - T_COLD) / (T_STORE_REF - T_COLD)


def slot_times(n_days=YEAR_DAYS):
    """Middle of every 10-minute slot of the year, s."""
    return (np.arange(n_days * SLOTS_PER_DAY) + 0.5) * SLOT_MIN * 60.0


__all__ = ["Occupants", "TYPES", "simulate_occupancy", "day_profile", "litres_at_60",
           "ACTIVE", "ASLEEP", "ABSENT", "DAY_S"]
