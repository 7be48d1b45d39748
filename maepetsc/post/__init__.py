"""Results: derived quantities (tip, top surface, fields), output files, performance accounting."""
