; input: problem
; expect unsupported at "at": timed initial literals
(define (problem p1)
  (:domain bw)
  (:objects a b c - block)
  (:init (clear a) (clear b) (ontable a) (on b c) (handempty) (at 10 (clear c))
         (= (total-cost) 0) (= (weight a) 1) (= (weight b) 2) (= (weight c) 3))
  (:goal (and (on a b) (not (clear c))))
  (:metric minimize (total-cost)))
