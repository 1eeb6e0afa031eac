# formation: placeholder library until its issue lands.
