"""What a run leaves behind: files (io), figures (plots), movies (movie) and the report page."""
