"""Export to controllers: joint trajectory → decimated, unit-explicit instruction list →
pure formatters (FANUC TP ``.ls``, ABB RAPID ``.mod``, XML of Fig. 7.10, joints CSV) → one
atomic writer (Ch. 6–7 of the seed). Degrees, millimetres and controller units appear
only here."""
