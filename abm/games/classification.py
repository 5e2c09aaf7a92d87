"""The last two words and the class of a converged run (docs/model.md §7).

A pure function of the logged records (word events, words' sources, commitment events,
the convergence instant), so the same numbers can be recomputed from the store by SQL
(``sql/last_two_words.sql``); a test checks that both agree.

- ``w_f``: the final word. ``w_e``: the last other word to become extinct (same instant:
  most holders at the start of that step; then a random key drawn at the word's creation).
- ``t2``: start of the final two-word period, the interval ending when ``w_e`` vanished
  during which the vocabulary was exactly ``{w_f, w_e}``. If the vocabulary dropped from
  three or more words straight to ``{w_f}``, ``t2`` is the instant ``w_e`` vanished and
  ``direct_drop`` is set.
- The selected source at an instant counts every commitment change up to and including it.
- Class: first letter O if ``w_f``'s source is selected at ``t_conv``, second letter O if
  ``w_e``'s source is selected at ``t2`` (option ``second_letter_at: t_conv``: at
  ``t_conv`` too); a letter read at a tied instant counts half O, half X; both tied: a
  same-source pair is half OO, half XX, a cross pair half OX, half XO.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from abm.games.base import SOURCES

CLASSES = ("OO", "OX", "XO", "XX")
_SOURCE = dict(enumerate(SOURCES)) # source code -> letter: 1 A, 2 B, ...


@dataclass
class LastTwoWords:
    converged: bool
    t_conv: float | None = None
    w_f: int | None = None
    w_e: int | None = None
    w_f_source: str | None = None
    w_e_source: str | None = None
    t2: float | None = None
    direct_drop: bool | None = None
    selected_at_conv: str | None = None
    selected_at_t2: str | None = None
    weights: dict[str, float] = field(default_factory=dict)
    weights_t_conv: dict[str, float] = field(default_factory=dict)  # both letters at t_conv
    split_at_conv: float | None = None

    @property
    def label(self) -> str | None:
        """The class, 'tie' when it is split between classes, None if undefined."""
        if not self.weights:
            return None
        whole = [c for c, w in self.weights.items() if w == 1.0]
        return whole[0] if whole else "tie"

    def columns(self) -> dict:
        out = {
            "converged": self.converged,
            "t_conv": self.t_conv,
            "w_f": self.w_f,
            "w_e": self.w_e,
            "w_f_source": self.w_f_source,
            "w_e_source": self.w_e_source,
            "t2": self.t2,
            "direct_drop": self.direct_drop,
            "selected_at_conv": self.selected_at_conv,
            "selected_at_t2": self.selected_at_t2,
            "class": self.label,
            "split_at_conv": self.split_at_conv,
        }
        for c in CLASSES:
            out[f"w_{c.lower()}"] = self.weights.get(c) if self.weights else None
        for c in CLASSES:
            out[f"w_{c.lower()}_t_conv"] = (self.weights_t_conv.get(c) if self.weights_t_conv
                                            else None)
        return out


def committed_counts(commitments: list[tuple[float, int, int]], t: float,
                     n_sources: int = 2) -> tuple[int, ...]:
    """(|P_1|, ..., |P_K|), by default (|P_A|, |P_B|), after every commitment change at
    times <= t."""
    counts = [0] * (n_sources + 1)
    for t_ev, old, new in commitments:
        if t_ev > t:
            continue
        counts[new] += 1
        counts[old] -= 1
    return tuple(counts[1:])


def leaders(counts: tuple[int, ...]) -> tuple[str, ...]:
    """The sources with the most committed robots (several on a tie)."""
    best = max(counts)
    return tuple(_SOURCE[i + 1] for i, c in enumerate(counts) if c == best)


def selected(counts: tuple[int, ...]) -> str:
    """The selected source, 'tie' when several lead (docs/model.md §4.9)."""
    top = leaders(counts)
    return top[0] if len(top) == 1 else "tie"


def _tied(sel: str | tuple[str, ...]) -> tuple[str, ...]:
    """The sources a selection reading stands for: one, or the tied ones ('tie': A, B)."""
    if isinstance(sel, tuple):
        return sel
    return ("A", "B") if sel == "tie" else (sel,)


def class_weights(source_f: str, sel_conv: str | tuple[str, ...], source_e: str,
                  sel_t2: str | tuple[str, ...]) -> dict[str, float]:
    """docs/model.md §7's class of a (w_f, w_e) pair, with the tie rules: a letter read at
    a tie among m sources is O with probability 1/m if its word's source is one of them;
    when both letters are read at the same tie, one selected source is drawn for both
    (two sources: a same-source pair is half OO, half XX, a cross pair half OX, half XO)."""
    conv, second = _tied(sel_conv), _tied(sel_t2)
    if len(conv) > 1 and set(conv) == set(second):
        m = len(conv)
        oo = float(source_f == source_e and source_f in conv) / m
        ox = float(source_f in conv and source_e != source_f) / m
        xo = float(source_e in conv and source_e != source_f) / m
        return {"OO": oo, "OX": ox, "XO": xo, "XX": 1.0 - oo - ox - xo}
    p1 = float(source_f in conv) / len(conv)
    p2 = float(source_e in second) / len(second)
    return {"OO": p1 * p2, "OX": p1 * (1 - p2), "XO": (1 - p1) * p2, "XX": (1 - p1) * (1 - p2)}


def classify(word_events: list[tuple], word_source: dict[int, int], word_key: dict[int, float],
             commitments: list[tuple[float, int, int]], t_conv: float | None,
             second_letter_at: str = "t2", n_sources: int = 2) -> LastTwoWords:
    """The run's last two words and class from its records (see the module docstring).

    ``second_letter_at`` (docs/model.md §12.3): ``t2`` reads the second letter at t2,
    ``t_conv`` at convergence; the weights of the other rule are kept too. With more than
    two sources (§16.1), O is the selected source among all ``n_sources`` and X any
    other; a letter read at a tie among m sources counts 1/m O."""
    if t_conv is None:
        return LastTwoWords(converged=False)
    extinct = {w: (t, holders) for t, w, kind, holders, _ in word_events
               if kind == "extinct" and t <= t_conv}
    created = [w for t, w, kind, _, _ in word_events if kind == "created" and t <= t_conv]
    survivors = [w for w in created if w not in extinct]
    if len(survivors) != 1:
        raise ValueError(f"a converged run must keep exactly one word, found {survivors}")
    w_f = survivors[0]
    counts_conv = committed_counts(commitments, t_conv, n_sources)
    committed = sum(counts_conv)
    out = LastTwoWords(
        converged=True, t_conv=t_conv, w_f=w_f, w_f_source=_SOURCE[word_source[w_f]],
        selected_at_conv=selected(counts_conv),
        split_at_conv=(committed - max(counts_conv)) / committed if committed else None,
    )
    tie_conv = leaders(counts_conv)
    if not extinct:
        return out  # only one word was ever created: no last-two-words class
    w_e = max(extinct, key=lambda w: (extinct[w][0], extinct[w][1], word_key[w]))
    t_e = extinct[w_e][0]
    before = [e for e in word_events if e[0] < t_e]
    size_before = before[-1][4] if before else 0
    if size_before == 2:
        t2, direct = before[-1][0], False
    else:
        t2, direct = t_e, True
    out.w_e, out.w_e_source, out.t2, out.direct_drop = w_e, _SOURCE[word_source[w_e]], t2, direct
    counts_t2 = committed_counts(commitments, t2, n_sources)
    out.selected_at_t2 = selected(counts_t2)
    at_t2 = class_weights(out.w_f_source, tie_conv, out.w_e_source, leaders(counts_t2))
    out.weights_t_conv = class_weights(out.w_f_source, tie_conv, out.w_e_source, tie_conv)
    out.weights = out.weights_t_conv if second_letter_at == "t_conv" else at_t2
    return out
