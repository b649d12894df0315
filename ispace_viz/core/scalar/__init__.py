"""Scalar twins of the one-robot step (Python floats; each mirrors one vectorized function and is
tested one to one against it): :mod:`.elements` (one formula at one point), :mod:`.field`,
:mod:`.guard`, :mod:`.robot`, :mod:`.step`.

Nothing is imported here: :mod:`.elements` and :mod:`.field` sit below the field package (whose
large evaluations run the compiled :func:`.field.field_sample`), :mod:`.step` above it.
"""
