<!-- Cyclone DDS pinned to loopback, multicast off: one host, tests, CI
     (../shared/reference/charts-scale-style.md §2.4). CYCLONEDDS_URI=file:///etc/echotwin/cyclonedds.xml -->
<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface name="lo"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address="127.0.0.1"/></Peers></Discovery>
</Domain></CycloneDDS>
