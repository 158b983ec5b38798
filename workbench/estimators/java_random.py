"""``java.util.Random``, bit for bit: the generator Weka seeds with ``-S``.

Weka 3.6 draws every random number of a classifier from ``new java.util.Random(seed)``; to
build the same model from the same seed, the workbench draws the same numbers. The generator
is the 48-bit linear congruential generator of the Java API documentation (Knuth, TAOCP vol. 2,
3.2.1): ``seed = (seed * 0x5DEECE66D + 0xB) mod 2**48``, ``next(bits)`` the top ``bits`` bits.
:meth:`JavaRandom.next_int` and :meth:`JavaRandom.next_double` are the documented algorithms
of ``nextInt(int bound)`` (with its rejection step) and ``nextDouble()``; they are checked
against the installed JDK in ``tests/estimators/test_weka_mlp.py``.

Pure Python: a fit draws one ``nextInt`` per training row (Weka's ``Instances.randomize``) and
one ``nextDouble`` per weight, ~10 ms for 11,000 rows.
"""

from __future__ import annotations

import numpy as np

_MULTIPLIER = 0x5DEECE66D
_ADDEND = 0xB
_MASK = (1 << 48) - 1
_INT_MAX = (1 << 31) - 1


class JavaRandom:
    """The sequence of ``new java.util.Random(seed)``.

    Parameters
    ----------
    seed : int
        Java's ``long`` seed (any Python int; taken modulo 2**64 as Java's two's complement).
    """

    def __init__(self, seed: int):
        self._state = (int(seed) ^ _MULTIPLIER) & _MASK

    def next_bits(self, bits: int) -> int:
        """``next(bits)``: the next state's top ``bits`` bits, as Java's (signed 32-bit) int."""
        self._state = (self._state * _MULTIPLIER + _ADDEND) & _MASK
        value = self._state >> (48 - bits)
        return value - (1 << 32) if value > _INT_MAX else value

    def next_int(self, bound: int) -> int:
        """``nextInt(bound)``: uniform in ``[0, bound)``, with Java's rejection of the biased tail."""
        if bound <= 0:
            raise ValueError(f"bound must be positive; received {bound!r}")
        r = self.next_bits(31)
        m = bound - 1
        if bound & m == 0:  # a power of two: the top bits
            return (bound * r) >> 31
        u = r
        r = u % bound
        while u - r + m > _INT_MAX:  # Java: the int sum overflows (turns negative)
            u = self.next_bits(31)
            r = u % bound
        return r

    def next_double(self) -> float:
        """``nextDouble()``: 53 random bits (26 then 27) scaled to ``[0, 1)``."""
        return ((self.next_bits(26) << 27) + self.next_bits(27)) * 2.0 ** -53

    def shuffle_order(self, n: int) -> np.ndarray:
        """Row order after Weka's ``Instances.randomize(random)`` of ``n`` rows (``order[i]`` = original row).

        ``for j = n-1 .. 1: swap(j, nextInt(j + 1))``.
        """
        order = np.arange(n)
        for j in range(n - 1, 0, -1):
            k = self.next_int(j + 1)
            order[j], order[k] = order[k], order[j]
        return order


__all__ = ["JavaRandom"]
