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

CLASSES = ("OO", "OX", "XO", "XX")
_SOURCE = {1: "A", 2: "B"}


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


def committed_counts(commitments: list[tuple[float, int, int]], t: float) -> tuple[int, int]:
    """(|P_A|, |P_B|) after every commitment change at times <= t."""
    n_a = n_b = 0
    for t_ev, old, new in commitments:
        if t_ev > t:
            continue
        n_a += (new == 1) - (old == 1)
        n_b += (new == 2) - (old == 2)
    return n_a, n_b


def selected(counts: tuple[int, int]) -> str:
    n_a, n_b = counts
    return "A" if n_a > n_b else "B" if n_b > n_a else "tie"


def class_weights(source_f: str, sel_conv: str, source_e: str, sel_t2: str) -> dict[str, float]:
    """docs/model.md §7's class of a (w_f, w_e) pair, with the tie rules."""
    if sel_conv == "tie" and sel_t2 == "tie":
        if source_f == source_e:
            return {"OO": 0.5, "OX": 0.0, "XO": 0.0, "XX": 0.5}
        return {"OO": 0.0, "OX": 0.5, "XO": 0.5, "XX": 0.0}
    p1 = 0.5 if sel_conv == "tie" else float(source_f == sel_conv)
    p2 = 0.5 if sel_t2 == "tie" else float(source_e == sel_t2)
    return {"OO": p1 * p2, "OX": p1 * (1 - p2), "XO": (1 - p1) * p2, "XX": (1 - p1) * (1 - p2)}


def classify(word_events: list[tuple], word_source: dict[int, int], word_key: dict[int, float],
             commitments: list[tuple[float, int, int]], t_conv: float | None,
             second_letter_at: str = "t2") -> LastTwoWords:
    """The run's last two words and class from its records (see the module docstring).

    ``second_letter_at`` (docs/model.md §12.3): ``t2`` reads the second letter at t2,
    ``t_conv`` at convergence; the weights of the other rule are kept too."""
    if t_conv is None:
        return LastTwoWords(converged=False)
    extinct = {w: (t, holders) for t, w, kind, holders, _ in word_events
               if kind == "extinct" and t <= t_conv}
    created = [w for t, w, kind, _, _ in word_events if kind == "created" and t <= t_conv]
    survivors = [w for w in created if w not in extinct]
    if len(survivors) != 1:
        raise ValueError(f"a converged run must keep exactly one word, found {survivors}")
    w_f = survivors[0]
    counts_conv = committed_counts(commitments, t_conv)
    n_a, n_b = counts_conv
    out = LastTwoWords(
        converged=True, t_conv=t_conv, w_f=w_f, w_f_source=_SOURCE[word_source[w_f]],
        selected_at_conv=selected(counts_conv),
        split_at_conv=min(n_a, n_b) / (n_a + n_b) if n_a + n_b else None,
    )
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
    out.selected_at_t2 = selected(committed_counts(commitments, t2))
    at_t2 = class_weights(out.w_f_source, out.selected_at_conv, out.w_e_source,
                          out.selected_at_t2)
    out.weights_t_conv = class_weights(out.w_f_source, out.selected_at_conv, out.w_e_source,
                                       out.selected_at_conv)
    out.weights = out.weights_t_conv if second_letter_at == "t_conv" else at_t2
    return out
