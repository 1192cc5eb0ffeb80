"""Tests of aispo.data.datasets."""
