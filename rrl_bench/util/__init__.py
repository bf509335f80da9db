"""Small helpers every layer may use: GL backend, processes, locks, atomic files, progress, shipped folders, seeding."""
