<!-- Cyclone DDS on a simulator centre's LAN without multicast: name the interface, list every host
     of the exercise as a peer (host names resolve at start), allow enough participants per host.
     Edit the interface and the peers; see docs/operations.md "DDS bus and deployment". -->
<CycloneDDS><Domain id="any">
  <General>
    <Interfaces><NetworkInterface name="eth0"/></Interfaces>
    <AllowMulticast>false</AllowMulticast>
  </General>
  <Discovery>
    <ParticipantIndex>auto</ParticipantIndex>
    <MaxAutoParticipantIndex>20</MaxAutoParticipantIndex>
    <Peers>
      <Peer address="sim-ship1"/>
      <Peer address="sim-ship2"/>
      <Peer address="sim-instructor"/>
    </Peers>
  </Discovery>
</Domain></CycloneDDS>
