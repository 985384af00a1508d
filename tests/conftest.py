"""Fixtures shared by the figure tests: a constrained-layout figure and one Axes on it,
closed after each test (a test file may define its own instead)."""

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import pytest  # noqa: E402


@pytest.fixture
def fig():
    figure = plt.figure(layout="constrained")
    yield figure
    plt.close(figure)


@pytest.fixture
def ax(fig):
    return fig.subplots()
