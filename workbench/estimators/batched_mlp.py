"""An MLP classifier whose ``batch_size`` is an upper bound: small tables train in one batch, silently.

scikit-learn's :class:`~sklearn.neural_network.MLPClassifier` warns ("Got `batch_size` ... larger
than sample size. It is going to be clipped") whenever an integer ``batch_size`` exceeds the
training rows, then clips it. The zoo's ``mlp`` uses batches of 1,000 rows (far fewer optimiser
steps per epoch than the default 200 on the studies' tables of ~10,000 rows); on a user's table
of a few hundred rows that clip is expected, so it is not worth a warning. Everything else is
``MLPClassifier`` unchanged (same parameters, same fitted attributes, same predictions).
"""

from __future__ import annotations

import warnings

from sklearn.neural_network import MLPClassifier


class BatchedMLPClassifier(MLPClassifier):
    """:class:`~sklearn.neural_network.MLPClassifier` with ``batch_size`` clipped to the rows without a warning."""

    def fit(self, X, y):
        """Fit the network (see :meth:`sklearn.neural_network.MLPClassifier.fit`).

        Returns
        -------
        self
        """
        with warnings.catch_warnings():
            warnings.filterwarnings("ignore", message="Got `batch_size` less than 1 or larger than sample size",
                                    category=UserWarning)
            return super().fit(X, y)
