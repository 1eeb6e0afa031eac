# render: placeholder library until its issue lands.
