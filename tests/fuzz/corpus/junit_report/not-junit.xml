<?xml version="1.0" encoding="UTF-8"?>
<coverage line-rate="0.81" branch-rate="0.64" version="7.3.2">
  <packages/>
</coverage>
